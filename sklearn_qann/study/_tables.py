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
from ._comparisons import outcome
from ._render import fmt, pm
from ._robustness import CONDITIONS
from ._robustness import SPLIT as ROBUSTNESS
from ._settings import NETWORKS, TARGETS, UNITS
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


#: What each protocol's swarm tunes, in words.
TUNED = {"learning_rate_init": "learning rate", "alpha": "L2 penalty"}


def _main_searches(searches):
    """The searches on all the tuning robots at the one-split fitness, by
    protocol and network: ``{(protocol, network): [record per seed]}``."""
    out = {}
    for key, s in searches.items():
        if key.splits == 1 and key.size == 0:
            out.setdefault((key.protocol, key.network), []).append(s)
    return out


def table3(searches):
    """Table 3's analogue: each network's tuned value, swarm seed by seed.

    One row per protocol and network, each repeat of its swarm in order,
    with the paper's learning rate (as published) under the paper protocol.
    """
    rows = []
    for (protocol, network), records in _main_searches(searches).items():
        param = records[0]["param"]
        paper = PAPER_LEARNING_RATES[network] if param == "learning_rate_init" else None
        rows.append(
            {
                "network": network,
                "protocol": protocol,
                "tuned": TUNED.get(param, param),
                "value per swarm seed": ", ".join(
                    fmt(r["best_value"]) for r in records
                ),
                # As published (repr keeps every digit the paper gives).
                "paper's value": repr(paper) if paper is not None else "-",
                "best hold-out RMSE per seed": ", ".join(
                    fmt(-r["best_score"]) for r in records
                ),
                "swarm steps per seed": ", ".join(str(r["n_steps"]) for r in records),
                "candidates diverged / collapsed": ", ".join(
                    f"{r['n_diverged']} / {r['n_collapsed']} of {len(r['scores'])}"
                    for r in records
                ),
            }
        )
    return pd.DataFrame(rows)


def table4(trials, protocol, epochs):
    """Table 4's analogue: training RMSE by epoch, validation RMSE, the paper's.

    Under a network that learned a target in some trials and failed in
    others, the learned and the failed fits are rows of their own (the mean
    of a two-way outcome describes neither).
    """
    rows = trials[(trials.split.str.endswith("random")) & (trials.protocol == protocol)]
    out = []
    for network in NETWORKS:
        for t in TARGETS:
            sub_all = rows[rows.network == network]
            flags = sub_all[f"learned_{t}"].astype(bool)
            groups = [("learned", sub_all[flags]), ("failed", sub_all[~flags])]
            if not flags.all() and flags.any():
                groups = [g for g in groups if not g[1].empty]
            else:
                groups = [("learned" if flags.all() else "failed", sub_all)]
            for fate, sub in groups:
                out.append(_table4_row(network, t, fate, sub, epochs, protocol))
    return pd.DataFrame(out)


def _table4_row(network, t, outcome, sub, epochs, protocol):
    paper = PAPER_TABLE4[(network, t)]
    row = {"fits": f"{network}, {t} [{UNITS[t]}]: {outcome} ({len(sub)} fits)"}
    step = "epoch" if protocol == "paper" else "iteration"
    for e in epoch_checkpoints(epochs):
        row[f"train, {step} {e}"] = sub[f"train_rmse_{t}_epoch_{e}"].mean()
    row["validation (mean ± sd)"] = pm(
        sub[f"val_rmse_{t}"].mean(), sub[f"val_rmse_{t}"].std()
    )
    row["paper: train (epoch: RMSE); validation"] = (
        ", ".join(f"{e}: {v:g}" for e, v in paper["train"].items())
        + f"; {paper['val']:g}"
    )
    row["mean predictor (validation)"] = sub[f"mean_val_rmse_{t}"].mean()
    return row


def _arm(c):
    return f"{c['split']}, {c['protocol']}"


def _p(part):
    return f"{part['p']:.2g} ({part.get('p_holm', math.nan):.2g})"


def verdict_table(comps):
    """The verdicts at a glance: one row per split, protocol and target."""
    rows = []
    for c in comps:
        unit = UNITS[c["target"]]
        s, cond = c["success"], c["conditional"]
        rows.append(
            {
                "trials": _arm(c),
                "target": c["target"],
                "verdict": outcome(c),
                "learned QANN / CANN": f"{s['k_a']} / {s['k_b']} of {s['n']}",
                "McNemar p (Holm)": _p(s),
                "QANN - CANN where both learned [95 % CI]": (
                    f"{cond['mean_diff']:+.3g} {unit} ({cond['pct_diff']:+.0f} %) "
                    f"[{cond['ci_low']:.3g}, {cond['ci_high']:.3g}], {cond['n']} trials"
                    if cond["n"] >= 2
                    else f"- ({cond['n']} trials)"
                ),
                "p (Holm)": _p(cond) if cond["n"] >= 2 else "-",
                "mean over every trial, QANN / CANN": (
                    f"{fmt(c['mean_a'])} / {fmt(c['mean_b'])} {unit}"
                ),
            }
        )
    return pd.DataFrame(rows)


def replication_table(comps, settings):
    """The randomised splits' verdict at every swarm seed, per protocol and
    target: what moves when the tuned value moves (as another CPU's
    rounding can move it)."""
    out = []
    for protocol in settings.protocols:
        for t in TARGETS:
            row = {"protocol": protocol, "target": t}
            verdicts = []
            for k in range(settings.swarm_seeds):
                split = settings.random_split(swarm_seed=k)
                c = next(
                    (
                        c
                        for c in comps
                        if (c["split"], c["protocol"], c["target"])
                        == (split, protocol, t)
                    ),
                    None,
                )
                verdict = "-" if c is None else outcome(c)
                row[f"swarm seed {k}"] = verdict
                verdicts.append(verdict)
            row["the same at every seed"] = "yes" if len(set(verdicts)) == 1 else "no"
            out.append(row)
    return pd.DataFrame(out)


def comparison_table(comps):
    """Where both learned, in full: means, the design's test and its power."""
    out = []
    for c in comps:
        cond = c["conditional"]
        out.append(
            {
                "trials": _arm(c),
                "target": c["target"],
                "both learned": cond["n"],
                "QANN": pm(cond["mean_a"], cond["sd_a"]),
                "CANN": pm(cond["mean_b"], cond["sd_b"]),
                "test (Wilcoxon p)": f"{cond['test']} ({fmt(cond['wilcoxon_p'])})",
                "detectable at 80 % power": cond["mdd"],
                "with unlimited trials": cond["mdd_limit"],
            }
        )
    return pd.DataFrame(out)


def _flags(column):
    """How many rows of a boolean column with gaps are true."""
    return int(column.fillna(False).astype(bool).sum())


def health_table(trials, epochs):
    """Diverged, short, collapsed and failed fits per split, protocol,
    network and noise level.

    "ran short": a gradient-descent fit (the paper protocol) that ended
    before its last epoch without diverging; L-BFGS stops when converged.
    """
    rows = trials[~trials.network.isin(list(LEAST_SQUARES))]  # nothing fitted
    if "test_robots" in rows:
        # The robustness section tests a nominal-trained network twice: one fit.
        rows = rows[rows["test_robots"].ne("nominal")]
    out = []
    for (split, protocol, network, noise), sub in rows.groupby(
        ["split", "protocol", "network", "noise_mm"], sort=False
    ):
        diverged = sub["diverged"].fillna(False).astype(bool)
        short = (sub["n_iter"] < epochs) & ~diverged
        out.append(
            {
                "trials": f"{split}, {protocol}",
                "network": network,
                "noise [mm]": noise,
                "fits": len(sub),
                "diverged": int(diverged.sum()),
                "ran short": int(short.sum()) if protocol == "paper" else "-",
                "collapsed mass / inertia": (
                    f"{_flags(sub['collapsed_mass'])} / "
                    f"{_flags(sub['collapsed_inertia'])}"
                ),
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
            row[f"{t}: median epochs (L-BFGS: iterations)"] = e.median()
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
                out.append(row)
    return pd.DataFrame(out)
