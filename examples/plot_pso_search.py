"""
=====================================================
A particle swarm tunes the learning rate of a QANN
=====================================================

Numbi et al. (2025) chose the learning rates of their networks with particle
swarm optimisation (50 particles, initial velocities of 0.5 of the range,
100 iterations). :func:`sklearn_qann.paper_learning_rate_search` builds that
search as a :class:`sklearn_qann.PSOSearchCV`; here it is shrunk to 12
particles and 15 iterations, with a log-uniform prior, on a small regression
problem so that it runs in well under a minute.

The left panel shows every particle's learning rate at every iteration and
the global best; the right panel the convergence curve (the best
cross-validated RMSE so far).

Run it with ``python examples/plot_pso_search.py``; it writes
``examples/plot_pso_search.png``.
"""

import os
import warnings

import matplotlib

if not os.environ.get("DISPLAY"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from sklearn.datasets import make_friedman1
from sklearn.exceptions import ConvergenceWarning
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from sklearn_qann import QANNRegressor, paper_learning_rate_search

# %%
# Data and model: standardised inputs, a standardised target, and a QANN
# (Q-ReLU hidden layer, Q-Linear output) trained by full-batch gradient descent.
X, y = make_friedman1(n_samples=200, n_features=5, noise=0.5, random_state=0)
y = (y - y.mean()) / y.std()
model = make_pipeline(
    StandardScaler(),
    QANNRegressor(hidden_layer_sizes=(10,), solver="gd", max_iter=200, random_state=0),
)

# %%
# The paper's search, shrunk. ``low`` is 1e-5 rather than the paper's 0: a
# learning rate of 0 never trains, and a log-uniform prior needs ``low > 0``.
search = paper_learning_rate_search(
    model,
    param_name="qannregressor__learning_rate_init",
    prior="log-uniform",
    cv=3,
    random_state=0,
    verbose=1,
)
search.set_params(n_particles=12, n_iterations=15)
with warnings.catch_warnings():
    # 200 epochs are deliberately short: every candidate "has not converged".
    warnings.simplefilter("ignore", ConvergenceWarning)
    search.fit(X, y)

best_lr = search.best_params_["qannregressor__learning_rate_init"]
print(f"best learning rate: {best_lr:.4g}, CV RMSE: {-search.best_score_:.4f}")

# %%
# Particles over iterations and the convergence curve.
dim = search.dimensions_["qannregressor__learning_rate_init"]
positions = search.swarm_history_["positions"][:, :, 0]  # unit cube
rates = np.vectorize(dim.from_unit)(positions)
steps = np.arange(positions.shape[0])

fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
for particle in range(rates.shape[1]):
    ax0.plot(steps, rates[:, particle], "-", color="0.8", lw=0.8, zorder=1)
sc = ax0.scatter(
    np.repeat(steps, rates.shape[1]),
    rates.ravel(),
    c=-search.swarm_history_["scores"].ravel(),
    cmap="viridis_r",
    s=14,
    zorder=2,
)
ax0.axhline(best_lr, color="C3", ls="--", label=f"best = {best_lr:.3g}")
ax0.set(
    xlabel="iteration",
    ylabel="learning_rate_init",
    yscale="log",
    title="particles",
)
ax0.legend(loc="lower right")
fig.colorbar(sc, ax=ax0, label="CV RMSE")
ax1.plot(steps, -search.convergence_curve_, "o-")
ax1.set(xlabel="iteration", ylabel="best CV RMSE so far", title="convergence")
out = (
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "plot_pso_search.png")
    if "__file__" in globals()
    else "plot_pso_search.png"
)
fig.savefig(out, dpi=120)
print(f"figure written to {out}")
