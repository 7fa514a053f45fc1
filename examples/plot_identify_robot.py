"""
Identify a robot from its logs
==============================

The package's main job on a real robot: describe the robot, train an
identifier on simulated logs that are as noisy as the robot's, then read the
robot's logged runs and estimate its mass and yaw inertia with intervals.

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
    n_robots=1500,
    n_calibration=300,
    n_validation=200,
    max_runs=5,
    random_state=0,
).fit()
print(identifier.validation_["rmse"], identifier.validation_["coverage"])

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
# ``profile`` turns a log into the simulator's features; ``predict_interval``
# gives 90 % split-conformal intervals for one run, ``predict_combined`` one
# estimate from several runs of one robot, with an interval calibrated for
# that many runs.
fig, axes = plt.subplots(1, 2, figsize=(10, 4))
for i, (mass, inertia) in enumerate(truth):
    X = np.array([identifier.profile(read_log(files[i, r])) for r in range(5)])
    single = identifier.predict_interval(X, confidence=0.9)
    combined = identifier.predict_combined(X, confidence=0.9)
    for j, ax in enumerate(axes):
        value = (mass, inertia)[j]
        estimates = single[:, j].mean(axis=1)
        errors = (single[:, j, 1] - single[:, j, 0]) / 2
        ax.errorbar(
            i + np.linspace(-0.3, 0.1, 5),
            estimates - value,
            yerr=errors,
            fmt="o",
            color="tab:blue",
            label="one run" if i == 0 else None,
        )
        half = (combined.interval[j, 1] - combined.interval[j, 0]) / 2
        ax.errorbar(
            i + 0.25,
            combined.estimate[j] - value,
            yerr=half,
            fmt="s",
            color="tab:red",
            label="five runs combined" if i == 0 else None,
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
# ``sklearn-qann train --out identifier.skops`` trains the default identifier
# (8000 robots) and saves it without pickle; then
# ``sklearn-qann identify identifier.skops robot0_run*.csv robot0_run*.mcap
# --same-robot`` prints a row per log and the combined row. Logs that carry
# ``drive_force`` and ``steering`` (the CSV files here) also get a
# least-squares estimate from the logged commands beside the network's.
