"""
Classical and quantum-inspired activations
==========================================

The paper's Figures 3-5: each quantum-inspired activation beside its classical
counterpart, with the exact derivatives the networks train with.

- Q-Sigmoid ``sin(pi/2 sigmoid(z))^2`` saturates faster than the sigmoid and
  meets it at ``z = 0`` (both 0.5).
- Q-ReLU ``z sin(pi/2 sigmoid(z))^2`` is a smooth gate with a small negative
  lobe (minimum about -0.175 near ``z = -0.79``), not zero for ``z < 0``.
- Q-Linear bends the identity near 0 (slope 1/2 there) and tends to it.
"""

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from sklearn_qann.activations import ACTIVATIONS, DERIVATIVES

PAIRS = [("logistic", "qsigmoid"), ("relu", "qrelu"), ("identity", "qlinear")]
z = np.linspace(-6, 6, 1201)

# %%
# Functions (top row) and derivatives (bottom row).
fig, axes = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True)
for col, (classical, quantum) in enumerate(PAIRS):
    for row, table in enumerate((ACTIVATIONS, DERIVATIVES)):
        ax = axes[row, col]
        ax.plot(z, table[classical](z), label=classical, lw=2, color="tab:blue")
        ax.plot(z, table[quantum](z), label=quantum, lw=2, ls="--", color="tab:red")
        ax.axhline(0, color="0.8", lw=0.8)
        ax.axvline(0, color="0.8", lw=0.8)
        ax.grid(alpha=0.3)
        ax.set_title(f"{classical} vs {quantum}" + (" (derivative)" if row else ""))
        ax.legend(loc="upper left")
    axes[1, col].set_xlabel("z")
axes[0, 0].set_ylabel("f(z)")
axes[1, 0].set_ylabel("f'(z)")
fig.suptitle(
    "Classical and quantum-inspired activations (Numbi et al. 2025, Figs. 3-5)"
)
fig.tight_layout()

# %%
# Save next to this script (in the working folder where there is no
# ``__file__``, as in the documentation build); ``plt.show()`` when run
# interactively.
out = (
    Path(__file__).with_suffix(".png")
    if "__file__" in globals()
    else Path("plot_activations.png")
)
fig.savefig(out, dpi=110)
print(f"saved {out}")
if plt.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo"):
    plt.show()
