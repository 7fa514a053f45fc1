"""The report's tables beside the paper's numbers, each a DataFrame.

Pure functions of ``trials.csv`` (a DataFrame), the search records and the
comparisons (:mod:`._comparisons`); their cells are formatted when the
report is rendered (:func:`~sklearn_qann.study._render.fmt`).
"""

from __future__ import annotations

import math

import pandas as pd

from ..networks import PAPER_LEARNING_RATES
from ..robot import FEATURE_KINDS
from ._comparisons import better
from ._render import fmt, pm
from ._robustness import CONDITIONS
from ._robustness import SPLIT as ROBUSTNESS
from ._settings import NETWORKS, TARGETS, UNITS
from ._tasks import one_split
from ._trials import LEAST_SQUARES, epoch_checkpoints

#: The paper's published numbers (PAPER_NOTES.md: Table 4 and Section 3.3):
#: training RMSE by epoch, and validation RMSE.
PAPER_TABLE4 = {
    ("QANN", "mass"): {"train": {1: 4.30, 2000: 0.031, 5000: 0.0028}, "val": 0.003},
    ("QANN", "inertia"): {"train": {1: 0.038, 1000: 0.025, 5000: 0.013}, "val": 0.0195},
    ("CANN", "mass"): {"train": {1: 11.70, 2000: 0.041, 5000: 0.0031}, "val": 0.003},
    ("CANN", "inertia"): {"train": {1: 3.8, 1000: 0.71, 5000: 0.18}, "val": 0.125},
}
ARCHITECTURE = {
    "QANN": "20-20-2, Q-ReLU hidden, Q-Linear output",
    "CANN": "20-20-2, ReLU hidden, linear output",
}


def table3(searches):
    """Table 3's analogue: each network's architecture and tuned value.

    One row per search at the paper's one-split fitness, with the paper's
    learning rate (as published) under the paper protocol.
    """
    rows = []
    for key, s in one_split(searches).items():
        paper = (
            PAPER_LEARNING_RATES[key.network]
            if s["param"] == "learning_rate_init"
            else math.nan
        )
        rows.append(
            {
                "network": key.network,
                "protocol": key.protocol,
                "architecture": ARCHITECTURE[key.network],
                "tuned": s["param"],
                "value found": s["best_value"],
                # As published (repr keeps every digit the paper gives).
                "paper's value": repr(paper) if key.protocol == "paper" else "-",
                "best hold-out RMSE": -s["best_score"],
                "candidates": len(s["scores"]),
                "diverged / collapsed": f"{s['n_diverged']} / {s['n_collapsed']}",
            }
        )
    return pd.DataFrame(rows)


def table4(trials, protocol, epochs):
    """Table 4's analogue: training RMSE by epoch, validation RMSE, the paper's."""
    rows = trials[(trials.split.str.endswith("random")) & (trials.protocol == protocol)]
    out = []
    for network in NETWORKS:
        sub = rows[rows.network == network]
        for t in TARGETS:
            paper = PAPER_TABLE4[(network, t)]
            row = {"network": network, "target": f"{t} [{UNITS[t]}]"}
            for e in epoch_checkpoints(epochs):
                row[f"train, epoch {e}"] = sub[f"train_rmse_{t}_epoch_{e}"].mean()
            row["validation (mean ± sd)"] = pm(
                sub[f"val_rmse_{t}"].mean(), sub[f"val_rmse_{t}"].std()
            )
            row["paper: train (epoch: RMSE)"] = ", ".join(
                f"{e}: {v:g}" for e, v in paper["train"].items()
            )
            row["paper: validation"] = paper["val"]
            row["mean predictor (validation)"] = sub[f"mean_val_rmse_{t}"].mean()
            out.append(row)
    return pd.DataFrame(out)


def verdict_table(comps):
    """The verdicts at a glance: one row per split, protocol and target."""
    rows = []
    for c in comps:
        unit = UNITS[c["target"]]
        collapsed = c.get("collapsed") or {}
        rows.append(
            {
                "split": c["split"],
                "protocol": c["protocol"],
                "target": c["target"],
                "verdict": better(c),
                "QANN - CANN [95 % CI]": (
                    f"{c['mean_diff']:+.3g} {unit} ({c['pct_diff']:+.0f} %) "
                    f"[{c['ci_low']:.3g}, {c['ci_high']:.3g}]"
                ),
                "p": f"{c['p']:.2g}",
                "collapsed QANN / CANN": (
                    f"{collapsed.get('QANN', 0)} / {collapsed.get('CANN', 0)} "
                    f"of {c['n']}"
                ),
            }
        )
    return pd.DataFrame(rows)


def comparison_table(comps):
    """Every comparison in full: means, difference, interval, tests, wins."""
    return pd.DataFrame(
        [
            {
                "split": c["split"],
                "protocol": c["protocol"],
                "target": c["target"],
                "QANN": pm(c["mean_a"], c["sd_a"]),
                "CANN": pm(c["mean_b"], c["sd_b"]),
                "QANN - CANN": c["mean_diff"],
                "%": c["pct_diff"],
                "95 % CI": f"[{fmt(c['ci_low'])}, {fmt(c['ci_high'])}]",
                "detectable at 80 % power": c["mdd"],
                "test": c["test"],
                "p": c["p"],
                "Wilcoxon p": c["wilcoxon_p"],
                "QANN wins": f"{c['wins_a']}/{c['n']}",
                "mean predictor": c["floor"],
            }
            for c in comps
        ]
    )


def _flags(column):
    """How many rows of a boolean column with gaps are true."""
    return int(column.fillna(False).astype(bool).sum())


def health_table(trials):
    """Diverged, collapsed and failed fits per split, protocol, network, noise."""
    rows = trials[~trials.network.isin(list(LEAST_SQUARES))]  # nothing fitted
    if "test_robots" in rows:
        # The robustness section tests a nominal-trained network twice: one fit.
        rows = rows[rows["test_robots"].ne("nominal")]
    out = []
    for (split, protocol, network, noise), sub in rows.groupby(
        ["split", "protocol", "network", "noise_mm"], sort=False
    ):
        out.append(
            {
                "split": split,
                "protocol": protocol,
                "network": network,
                "noise [mm]": noise,
                "trials": len(sub),
                "diverged": _flags(sub["diverged"]),
                "collapsed mass": _flags(sub["collapsed_mass"]),
                "collapsed inertia": _flags(sub["collapsed_inertia"]),
                "failed": int((sub["error"].fillna("") != "").sum()),
            }
        )
    return pd.DataFrame(out)


def convergence_table(trials):
    """Epochs to a training R^2 of 0.99 on the randomised splits."""
    rows = trials[trials.split.str.endswith("random")]
    out = []
    for (protocol, network), sub in rows.groupby(["protocol", "network"], sort=False):
        row = {"protocol": protocol, "network": network}
        for t in TARGETS:
            e = sub[f"epochs_to_r2_99_{t}"]
            row[f"{t}: reached"] = f"{int(e.notna().sum())}/{len(e)}"
            row[f"{t}: median epochs"] = e.median()
        out.append(row)
    return pd.DataFrame(out)


def method_label(network):
    """A noise-sweep row's label: least squares says what it was given."""
    return LEAST_SQUARES[network][1] if network in LEAST_SQUARES else network


def noise_table(trials):
    """Validation RMSE per noise level: the networks, then least squares."""
    rows = trials[trials.split == "noise"]
    out = []
    for (noise, network), sub in rows.groupby(["noise_mm", "network"]):
        row = {"noise [mm]": noise, "method": method_label(network)}
        for t in TARGETS:
            row[f"validation {t} [{UNITS[t]}]"] = pm(
                sub[f"val_rmse_{t}"].mean(), sub[f"val_rmse_{t}"].std()
            )
        out.append(row)
    df = pd.DataFrame(out)
    methods = [*NETWORKS, *map(method_label, LEAST_SQUARES)]
    order = {m: i for i, m in enumerate(methods)}
    return df.sort_values(
        ["noise [mm]", "method"],
        key=lambda s: s.map(order) if s.name == "method" else s,
    )


def robustness_rows(trials):
    """The robustness section's rows of ``trials`` (empty when it did not run)."""
    return trials[trials.split == ROBUSTNESS]


def robustness_table(trials):
    """Validation RMSE and bias per feature set, training, test robots, network.

    Mean ± sd over the trials; the bias is the mean of predicted - true.
    """
    rows = robustness_rows(trials)
    out = []
    for features in FEATURE_KINDS:
        for training, test in CONDITIONS:
            for network in NETWORKS:
                sub = rows[
                    (rows.features == features)
                    & (rows.training == training)
                    & (rows.test_robots == test)
                    & (rows.network == network)
                ]
                if sub.empty:
                    continue
                row = {
                    "features": f"{features} ({int(sub.n_features.max())})",
                    "trained on": f"{training} robots",
                    "tested on": f"{test} robots",
                    "network": network,
                }
                for t in TARGETS:
                    rmse, bias = sub[f"val_rmse_{t}"], sub[f"val_bias_{t}"]
                    row[f"{t} RMSE [{UNITS[t]}]"] = pm(rmse.mean(), rmse.std())
                    row[f"{t} bias [{UNITS[t]}]"] = bias.mean()
                row["trials"] = int(sub[f"val_rmse_{TARGETS[0]}"].notna().sum())
                out.append(row)
    return pd.DataFrame(out)
