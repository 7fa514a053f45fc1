"""
RMSE profiles across the mass and inertia ranges, and what they identify
========================================================================

Top: the 20-window RMSE profile of the default scenario as mass sweeps
[5, 20] kg (inertia fixed) and as inertia sweeps [0.1, 0.25] kg m^2 (mass
fixed; shown as the change against the nominal robot, since inertia moves
the profile much less than mass).  Bottom: a standardised MLP (20 hidden
units, L-BFGS) inside a ``TransformedTargetRegressor``, trained on the
paper's 1000 robots, predicts the 100 validation robots' mass and inertia.
"""

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from sklearn.compose import TransformedTargetRegressor
from sklearn.metrics import r2_score
from sklearn.neural_network import MLPRegressor
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from sklearn_qann.robot import CarLikeRobotSimulator, make_paper_splits

sim = CarLikeRobotSimulator()
masses = np.linspace(5, 20, 7)
inertias = np.linspace(0.1, 0.25, 7)
by_mass = sim.transform(np.column_stack([masses, np.full(7, 0.175)]))
by_inertia = sim.transform(np.column_stack([np.full(7, 12.5), inertias]))
nominal = sim.transform([[12.5, 0.175]])[0]

# %%
X_train, X_test, y_train, y_test = make_paper_splits("1000/100", random_state=0)
model = TransformedTargetRegressor(
    regressor=make_pipeline(
        StandardScaler(),
        MLPRegressor(
            hidden_layer_sizes=(20,),
            solver="lbfgs",
            max_iter=2000,
            tol=1e-10,
            random_state=0,
        ),
    ),
    transformer=StandardScaler(),
).fit(X_train, y_train)
pred = model.predict(X_test)
r2 = r2_score(y_test, pred, multioutput="raw_values")
rmse = np.sqrt(((pred - y_test) ** 2).mean(axis=0))
print(f"validation R^2: mass {r2[0]:.6f}, inertia {r2[1]:.6f}")
print(f"validation RMSE: mass {rmse[0]:.4f} kg, inertia {rmse[1]:.6f} kg m^2")

# %%
fig, axes = plt.subplots(2, 2, figsize=(12, 8.5))
idx = np.arange(20)
cmap = plt.get_cmap("viridis")
for k, m in enumerate(masses):
    axes[0, 0].plot(idx, by_mass[k], color=cmap(k / 6), label=f"{m:.1f} kg")
axes[0, 0].set(
    xlabel="window", ylabel="RMSE [m]", title="Profile vs mass (Iz = 0.175 kg m$^2$)"
)
axes[0, 0].legend(fontsize=8, ncol=2)
for k, i in enumerate(inertias):
    axes[0, 1].plot(
        idx, by_inertia[k] - nominal, color=cmap(k / 6), label=f"{i:.3f} kg m$^2$"
    )
axes[0, 1].set(
    xlabel="window",
    ylabel="RMSE - nominal [m]",
    title="Profile change vs inertia (m = 12.5 kg)",
)
axes[0, 1].legend(fontsize=8, ncol=2)
for j, (name, unit) in enumerate([("mass", "kg"), ("inertia", "kg m$^2$")]):
    ax = axes[1, j]
    ax.plot(y_test[:, j], pred[:, j], "o", ms=4)
    lim = [y_test[:, j].min(), y_test[:, j].max()]
    ax.plot(lim, lim, "k--", lw=1)
    ax.set(
        xlabel=f"true {name} [{unit}]",
        ylabel=f"predicted {name} [{unit}]",
        title=f"Validation {name}: R$^2$ = {r2[j]:.5f}",
    )
fig.tight_layout()

# %%
out = (
    Path(__file__).with_suffix(".png")
    if "__file__" in globals()
    else Path("plot_rmse_profiles.png")
)
fig.savefig(out, dpi=110)
print(f"saved {out}")
