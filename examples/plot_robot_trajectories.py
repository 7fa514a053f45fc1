"""
Desired and actual paths of light, heavy and inert robots
=========================================================

The analogue of the paper's Figure 6: four robots at the corners of the
study's ranges (mass 5 and 20 kg, yaw inertia 0.1 and 0.25 kg m^2) follow the
default path with the same fixed PD controller.  The heavy robots lag on the
accelerating first straight and swing wide in the curves; inertia shows only
around curve entries and exits (right panel: the yaw-rate lag).
"""

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from sklearn_qann.robot import default_path, simulate

mass = np.array([5.0, 5.0, 20.0, 20.0])
inertia = np.array([0.1, 0.25, 0.1, 0.25])
res = simulate(mass, inertia)
ref = default_path().evaluate(res.time)

# %%
# Paths in the plane, and the position error over time.
fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
ax = axes[0]
ax.plot(res.desired_pose[:, 0], res.desired_pose[:, 1], "k--", lw=2, label="desired")
styles = ["tab:blue", "tab:cyan", "tab:red", "tab:orange"]
for k, color in enumerate(styles):
    label = f"m={mass[k]:g} kg, Iz={inertia[k]:g} kg m$^2$"
    ax.plot(res.pose[k, :, 0], res.pose[k, :, 1], color=color, lw=1.2, label=label)
ax.set(xlabel="X [m]", ylabel="Y [m]", title="Desired vs actual paths", aspect="equal")
ax.legend(fontsize=8, loc="lower left")

ax = axes[1]
for k, color in enumerate(styles):
    ax.plot(res.time, np.hypot(*res.error[k].T), color=color)
edges = np.linspace(0, res.time[-1], 21)
for e in edges:
    ax.axvline(e, color="0.85", lw=0.5, zorder=0)
ax.set(xlabel="t [s]", ylabel="|q_d - q| [m]", title="Position error (20 RMSE windows)")

ax = axes[2]
for k, color in enumerate(styles):
    ax.plot(res.time, ref["yaw_rate"] - res.velocity[k, :, 2], color=color)
ax.set(
    xlabel="t [s]",
    ylabel="r_d - r [rad/s]",
    title="Yaw-rate lag: inertia at curve entries",
)
fig.tight_layout()

# %%
out = (
    Path(__file__).with_suffix(".png")
    if "__file__" in globals()
    else Path("plot_robot_trajectories.png")
)
fig.savefig(out, dpi=110)
print(f"saved {out}")
print(
    "max position error per robot [m]:",
    np.round(np.hypot(res.error[..., 0], res.error[..., 1]).max(axis=1), 3),
)
