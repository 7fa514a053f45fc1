"""
Identify a robot from its logs
==============================

The package's main job on a real robot: describe the robot, train an
identifier on simulated logs that are as noisy as the robot's, then read the
robot's logged runs and estimate its mass and yaw inertia with intervals, in
three stages: the network's estimate from the log's features, a refinement
that fits the simulated run to the logged poses, and a model check of the
fit's residuals against the log's own noise.

Here the "real" robot is simulated too, so that the estimates can be checked
against the truth: three robots, each run five times along the reference
path, logged at 50 Hz with 1 mm of position noise, written as CSV files and
as MCAP bags (``nav_msgs/msg/Odometry``) and read back as a user's logs are.
The identifier is smaller than ``sklearn-qann train``'s default so that the
example runs in seconds; its intervals are calibrated all the same.
"""

# %%
# Describe the robot and train the identifier
# -------------------------------------------
# ``RobotConfig()`` holds the package's defaults: the nominal robot, the PD
# gains, the default path, mass in [5, 20] kg and inertia in [0.1, 0.25]
# kg m^2, 50 Hz logs with 1 mm noise. ``sklearn-qann config --out robot.toml``
# writes the same as a commented TOML file to edit.
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from sklearn_qann.identify import RobotConfig, RobotIdentifier
from sklearn_qann.robot import log_from_simulation, read_log, simulate, write_log

config = RobotConfig()
identifier = RobotIdentifier(
    config=config,
    n_robots=1000,
    n_calibration=200,
    n_validation=40,
    n_refined=60,
    max_runs=5,
    random_state=0,
).fit()
v = identifier.validation_
print("network:", v["rmse"], "refined:", v["rmse_refined"])
print("refined 90 % intervals cover", v["coverage_refined"])

# %%
# Log runs of three robots
# ------------------------
# Each run has its own noise. The logs are written as CSV and as MCAP files:
# ``read_log`` gives the same table from both.
folder = Path(tempfile.mkdtemp())
truth = np.array([[6.5, 0.22], [12.0, 0.12], [18.0, 0.19]])
files = {}
for i, (mass, inertia) in enumerate(truth):
    for run in range(5):
        result = simulate([mass], [inertia], noise_std=0.001, random_state=run)
        log = log_from_simulation(result, 0, sample_rate=config.sample_rate)
        suffix = "csv" if run % 2 == 0 else "mcap"
        files[i, run] = folder / f"robot{i}_run{run}.{suffix}"
        write_log(log, files[i, run])

csv, mcap = read_log(files[0, 0]), read_log(files[0, 1])
print(csv.head(3))
print(f"MCAP log: {len(mcap)} samples over {mcap['t'].iloc[-1]:.2f} s")

# %%
# Identify each run, and each robot from its five runs
# ----------------------------------------------------
# ``identify`` takes the logs through the three stages: each run alone, and
# with ``same_robot=True`` one more result from a joint fit of the five runs
# (one robot, shared constants), its interval narrower. Each result says
# whether the model check passed (``fit``), the residual of the fit and the
# noise read from the log. ``refine=False`` gives the network alone.
fig, axes = plt.subplots(1, 2, figsize=(10, 4))
for i, (mass, inertia) in enumerate(truth):
    logs = [read_log(files[i, r]) for r in range(5)]
    *single, joint = identifier.identify(logs, same_robot=True, confidence=0.9)
    network = identifier.identify(logs, refine=False, confidence=0.9)
    print(
        f"robot {i}: fit {[r.fit for r in single]}, residual "
        f"{single[0].residual_mm:.2f} mm, noise {single[0].noise_mm:.2f} mm"
    )
    for j, ax in enumerate(axes):
        value = (mass, inertia)[j]
        for results, offset, color, label in (
            (network, -0.3, "tab:gray", "network, one run"),
            (single, -0.05, "tab:blue", "refined, one run"),
            ([joint], 0.3, "tab:red", "refined, five runs jointly"),
        ):
            estimates = np.array([r.estimate[j] for r in results])
            halves = np.array([np.diff(r.interval[j])[0] / 2 for r in results])
            ax.errorbar(
                i + offset + np.linspace(0, 0.15, len(results)),
                estimates - value,
                yerr=halves,
                fmt="o",
                color=color,
                label=label if i == 0 else None,
            )
for ax, name in zip(axes, ["mass error [kg]", "inertia error [kg m$^2$]"]):
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set(xticks=range(3), xticklabels=[f"robot {i}" for i in range(3)], ylabel=name)
    ax.legend(loc="lower left", fontsize=8)
fig.suptitle("Estimate minus truth, with 90 % intervals")
fig.tight_layout()

# %%
# The same from the command line
# ------------------------------
# ``sklearn-qann train --out identifier.npz`` trains the default identifier
# (8000 robots) and saves it without pickle; then
# ``sklearn-qann identify identifier.npz robot0_run*.csv robot0_run*.mcap
# --same-robot`` prints a row per log and the combined row, with ``fit``,
# ``residual_mm`` and ``noise_mm``; ``--plot DIR`` draws each log's fit. Logs
# that carry ``drive_force`` and ``steering`` (the CSV files here) also get a
# least-squares estimate from the logged commands.
