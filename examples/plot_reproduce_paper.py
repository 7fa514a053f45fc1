"""
==========================================================
Reproduce the paper's study, reduced to under a minute
==========================================================

:func:`sklearn_qann.run_study` runs the whole study of Numbi, Fazilat & Zioui
(2025): a particle swarm tunes each network's learning rate (L2 penalty for
L-BFGS), then QANN and CANN are trained in paired trials, each on its own
randomised train/validation split, under the paper's protocol (raw data,
gradient descent) and a standardised one (scaled data, L-BFGS); then on the
paper's 50/21 grid split and in a sensor-noise sweep beside least squares.
It writes ``report.md``, ``report.html``, ``trials.csv``, ``config.json``,
``cv_results/`` and ``figures/`` into its output folder.

Here the study is shrunk (100/50 robots, 5 trials, 300 epochs, a 4 x 2
swarm). The full-size runs are ``sklearn-qann study`` (the quick preset) and
``sklearn-qann study --preset paper``.

Run it with ``python examples/plot_reproduce_paper.py``; it writes
``examples/plot_reproduce_paper.png`` and the study into a temporary folder.
"""

import os
import tempfile
import warnings

import matplotlib

if not os.environ.get("DISPLAY"):
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
from sklearn.exceptions import ConvergenceWarning

from sklearn_qann import run_study

# %%
# Run the reduced study. Every finished search and trial is saved as it
# ends: running it again into the same folder resumes instead of refitting.
out = os.path.join(tempfile.mkdtemp(), "study")
with warnings.catch_warnings():
    warnings.simplefilter("ignore", ConvergenceWarning)
    result = run_study(
        out=out,
        n_train=100,
        n_val=50,
        n_trials=5,
        epochs=300,
        n_particles=4,
        n_iterations=2,
        noise_mm=[0.0, 1.0],
        noise_trials=2,
        swarm_seeds=1,
        progress=False,
    )

# %%
# The verdicts: QANN against CANN over the paired trials, per protocol,
# split and target: how often each network learned the target, and where
# both did, the paired difference with its 95 % interval.
for line in result.verdicts:
    print(line)

# %%
# The paired trials themselves: each point is one trial, QANN's validation
# RMSE against CANN's on the same split; below the diagonal QANN is better.
trials = result.trials
random = trials[trials.split.str.endswith("random")]
fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
for ax, target, unit in zip(axes, ("mass", "inertia"), ("kg", "kg m$^2$")):
    for protocol, marker in (("paper", "o"), ("standardised", "^")):
        sub = random[random.protocol == protocol]
        q = sub[sub.network == "QANN"].set_index("trial")[f"val_rmse_{target}"]
        c = sub[sub.network == "CANN"].set_index("trial")[f"val_rmse_{target}"]
        ax.scatter(c, q.loc[c.index], marker=marker, label=f"{protocol} protocol")
    lims = [
        random[f"val_rmse_{target}"].min() / 2,
        random[f"val_rmse_{target}"].max() * 2,
    ]
    ax.plot(lims, lims, "k--", lw=1, label="equal")
    floor = random[f"mean_val_rmse_{target}"].mean()
    ax.axhline(floor, color="tab:red", ls=":", label="mean predictor")
    ax.set(
        xscale="log",
        yscale="log",
        xlabel=f"CANN validation RMSE [{unit}]",
        ylabel=f"QANN validation RMSE [{unit}]",
        title=f"{target}: paired trials",
    )
    ax.legend(fontsize=8)
fig.tight_layout()

# %%
png = (
    os.path.splitext(__file__)[0] + ".png"
    if "__file__" in globals()
    else "plot_reproduce_paper.png"
)
fig.savefig(png, dpi=100)
print(f"saved {png}; the report is {result.report}")
