"""The study's tables beside the paper's numbers, as report.md and report.html.

The report is a list of blocks (headings, paragraphs, tables, figures)
rendered twice: to Markdown with the figures beside it, and to one
self-contained HTML file with the figures embedded.
"""

from __future__ import annotations

import base64
import html
import math
import os

import numpy as np
import pandas as pd

from ..networks import PAPER_LEARNING_RATES
from . import _robustness as robustness
from ._statistics import ALPHA, paired_comparison, verdict
from ._trials import LEAST_SQUARES, TARGETS, UNITS, epoch_checkpoints, is_randomised

#: Splits of trials.csv that are sections of their own, not comparisons.
OWN_SECTIONS = ("noise", "learning", robustness.SPLIT)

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


def _fmt(v):
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return "-" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def _pm(mean, sd):
    return f"{_fmt(mean)} ± {_fmt(sd)}"


# --------------------------------------------------------------------- tables


def table3(searches):
    rows = []
    for (protocol, network), s in searches.items():
        paper = (
            PAPER_LEARNING_RATES[network]
            if s["param"] == "learning_rate_init"
            else math.nan
        )
        rows.append(
            {
                "network": network,
                "protocol": protocol,
                "architecture": ARCHITECTURE[network],
                "tuned": s["param"],
                "value found": s["best_value"],
                # As published (repr keeps every digit the paper gives).
                "paper's value": repr(paper) if protocol == "paper" else "-",
                "best hold-out RMSE": -s["best_score"],
                "candidates": len(s["scores"]),
                "diverged / collapsed": f"{s['n_diverged']} / {s['n_collapsed']}",
            }
        )
    return pd.DataFrame(rows)


def table4(trials, protocol, epochs):
    rows = trials[(trials.split.str.endswith("random")) & (trials.protocol == protocol)]
    out = []
    for network in ("QANN", "CANN"):
        sub = rows[rows.network == network]
        for t in TARGETS:
            paper = PAPER_TABLE4[(network, t)]
            row = {"network": network, "target": f"{t} [{UNITS[t]}]"}
            for e in epoch_checkpoints(epochs):
                row[f"train, epoch {e}"] = sub[f"train_rmse_{t}_epoch_{e}"].mean()
            row["validation (mean ± sd)"] = _pm(
                sub[f"val_rmse_{t}"].mean(), sub[f"val_rmse_{t}"].std()
            )
            row["paper: train (epoch: RMSE)"] = ", ".join(
                f"{e}: {v:g}" for e, v in paper["train"].items()
            )
            row["paper: validation"] = paper["val"]
            row["mean predictor (validation)"] = sub[f"mean_val_rmse_{t}"].mean()
            out.append(row)
    return pd.DataFrame(out)


def collapsed_counts(sub, target):
    """Trials per network whose ``target`` output collapsed to a constant."""
    column = f"collapsed_{target}"
    if column not in sub:
        return {}
    flags = sub[column].fillna(False).astype(bool)
    return {n: int(flags[sub.network == n].sum()) for n in ("QANN", "CANN")}


def compare(sub, target, n_train=None, n_test=None):
    """Paired QANN - CANN comparison of ``target`` over the trials in ``sub``."""
    q = sub[sub.network == "QANN"].set_index("trial")
    c = sub[sub.network == "CANN"].set_index("trial")
    trials_ = q.index.intersection(c.index)
    res = paired_comparison(
        q.loc[trials_, f"val_rmse_{target}"],
        c.loc[trials_, f"val_rmse_{target}"],
        n_train=n_train,
        n_test=n_test,
    )
    res["collapsed"] = collapsed_counts(sub, target)
    res["floor"] = float(sub[f"mean_val_rmse_{target}"].mean())
    return res


def comparisons(trials, settings):
    """Paired QANN - CANN validation RMSE per split, protocol and target."""
    out = []
    for split in trials.split.unique():
        if split in OWN_SECTIONS:
            continue
        rows = trials[trials.split == split]
        randomised = is_randomised(split)
        for protocol in rows.protocol.unique():
            sub = rows[rows.protocol == protocol]
            for t in TARGETS:
                res = compare(
                    sub,
                    t,
                    n_train=settings["n_train"] if randomised else None,
                    n_test=settings["n_val"] if randomised else None,
                )
                res.update(split=split, protocol=protocol, target=t)
                res["verdict"] = verdict(
                    res,
                    floor=res["floor"],
                    collapsed=res["collapsed"],
                    target=f"validation {t} RMSE",
                    unit=UNITS[t],
                    context=f"{protocol} protocol, {split} split",
                )
                out.append(res)
    return out


def better(c, alpha=ALPHA):
    """The verdict in two words: the better network, or no difference."""
    if c["n"] < 2 or not math.isfinite(c["p"]):
        return "too few trials"
    if c["p"] >= alpha:
        return "no difference"
    return ("QANN" if c["mean_diff"] < 0 else "CANN") + " better"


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
    return pd.DataFrame(
        [
            {
                "split": c["split"],
                "protocol": c["protocol"],
                "target": c["target"],
                "QANN": _pm(c["mean_a"], c["sd_a"]),
                "CANN": _pm(c["mean_b"], c["sd_b"]),
                "QANN - CANN": c["mean_diff"],
                "%": c["pct_diff"],
                "95 % CI": f"[{_fmt(c['ci_low'])}, {_fmt(c['ci_high'])}]",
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


def health_table(trials):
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
                "diverged": int(sub["diverged"].fillna(False).astype(bool).sum()),
                "collapsed mass": int(
                    sub["collapsed_mass"].fillna(False).astype(bool).sum()
                ),
                "collapsed inertia": int(
                    sub["collapsed_inertia"].fillna(False).astype(bool).sum()
                ),
                "failed": int((sub["error"].fillna("") != "").sum()),
            }
        )
    return pd.DataFrame(out)


def convergence_table(trials):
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


def _method(network):
    """A noise-sweep row's label: least squares says what it was given."""
    return LEAST_SQUARES[network][1] if network in LEAST_SQUARES else network


def noise_table(trials):
    """Validation RMSE per noise level: the networks, then least squares."""
    rows = trials[trials.split == "noise"]
    out = []
    for (noise, network), sub in rows.groupby(["noise_mm", "network"]):
        row = {"noise [mm]": noise, "method": _method(network)}
        for t in TARGETS:
            row[f"validation {t} [{UNITS[t]}]"] = _pm(
                sub[f"val_rmse_{t}"].mean(), sub[f"val_rmse_{t}"].std()
            )
        out.append(row)
    df = pd.DataFrame(out)
    methods = ["QANN", "CANN", *map(_method, LEAST_SQUARES)]
    order = {m: i for i, m in enumerate(methods)}
    return df.sort_values(
        ["noise [mm]", "method"],
        key=lambda s: s.map(order) if s.name == "method" else s,
    )


def robustness_rows(trials):
    """The robustness section's rows of ``trials`` (empty when it did not run)."""
    return trials[trials.split == robustness.SPLIT]


def robustness_table(trials):
    """Validation RMSE and bias per feature set, training, test robots, network.

    Mean ± sd over the trials; the bias is the mean of predicted - true.
    """
    rows = robustness_rows(trials)
    out = []
    for features in robustness.FEATURES:
        for training, test in robustness.CONDITIONS:
            for network in robustness.NETWORKS:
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
                    row[f"{t} RMSE [{UNITS[t]}]"] = _pm(rmse.mean(), rmse.std())
                    row[f"{t} bias [{UNITS[t]}]"] = bias.mean()
                row["trials"] = int(sub[f"val_rmse_{TARGETS[0]}"].notna().sum())
                out.append(row)
    return pd.DataFrame(out)


def _times(ratio):
    """A ratio in words: two significant digits, no exponent."""
    if not np.isfinite(ratio) or ratio <= 0:
        return _fmt(float(ratio))
    if ratio < 10:
        return f"{ratio:.2g}"
    digits = int(math.floor(math.log10(ratio))) - 1
    return f"{round(ratio, -digits):,.0f}"


def _changes(new, old):
    """Per target, ``new`` against ``old``: "13 and 28 times lower"."""
    words = [
        ("lower", _times(o / n)) if n <= o else ("higher", _times(n / o))
        for n, o in zip(new, old)
    ]
    if len({way for way, _ in words}) == 1:
        return f"{' and '.join(r for _, r in words)} times {words[0][0]}"
    return " and ".join(f"{r} times {way}" for way, r in words)


def _value(v, t):
    return f"{v:.3g} {UNITS[t]}"


def _pair(means, prefix="val_rmse_"):
    """The targets' values of one condition: "0.702 kg and 0.214 kg m^2"."""
    return " and ".join(_value(means[prefix + t], t) for t in TARGETS)


def _rmses(means):
    return [means[f"val_rmse_{t}"] for t in TARGETS]


def _condition_means(rows):
    """Mean validation RMSE and floor per (network, features, training, test)."""
    columns = [f"{p}val_rmse_{t}" for p in ("", "mean_") for t in TARGETS]
    keys = ["network", "features", "training", "test_robots"]
    means = rows.groupby(keys)[columns].mean()
    return {k: v for k, v in means.iterrows() if np.isfinite(v.to_numpy()).all()}


def _floor_note(means):
    """Where an error is no better than predicting the training mean."""
    worse = [
        f"{t} ({_value(means[f'mean_val_rmse_{t}'], t)})"
        for t in TARGETS
        if means[f"val_rmse_{t}"] >= means[f"mean_val_rmse_{t}"]
    ]
    if not worse:
        return ""
    return f", no better than predicting the mean on {' and '.join(worse)}"


def _mismatch_finding(network, ref, mis, rnd):
    ratios = " and ".join(_times(m / r) for m, r in zip(_rmses(mis), _rmses(ref)))
    return (
        f"Paper features: trained on nominal robots, {network}'s validation RMSE "
        f"on mismatched robots is {_pair(mis)}, {ratios} times its RMSE on nominal "
        f"robots ({_pair(ref)}){_floor_note(mis)}; randomising the constants in "
        f"training brings it to {_pair(rnd)}, "
        f"{_changes(_rmses(rnd), _rmses(mis))}."
    )


def _rich_finding(network, n_features, mis, rnd, paper_rnd):
    return (
        f"Rich features ({n_features}): on mismatched robots, {network} trained on "
        f"nominal robots errs by {_pair(mis)}; trained with randomised constants "
        f"by {_pair(rnd)}, {_changes(_rmses(rnd), _rmses(paper_rnd))} than with "
        "the paper's features."
    )


def robustness_findings(trials):
    """The section's sentences, from the mean RMSE of each condition.

    Per network: what the mismatch does to the nominal-trained network and
    what randomised training recovers, on the paper's features; then the
    rich features against the paper's. A sentence whose conditions did not
    all give finite errors is left out.
    """
    rows = robustness_rows(trials)
    if rows.empty:
        return []
    means = _condition_means(rows)
    out = []
    for network in robustness.NETWORKS:
        ref, mis, rnd = (
            means.get((network, "paper", *c)) for c in robustness.CONDITIONS
        )
        if ref is None or mis is None or rnd is None:
            continue
        out.append(_mismatch_finding(network, ref, mis, rnd))
        rich_mis = means.get((network, "rich", "nominal", "mismatched"))
        rich_rnd = means.get((network, "rich", "randomised", "mismatched"))
        if rich_mis is not None and rich_rnd is not None:
            n_features = int(rows[rows.features == "rich"].n_features.max())
            out.append(_rich_finding(network, n_features, rich_mis, rich_rnd, rnd))
    return out


# --------------------------------------------------------------------- render


def to_markdown(blocks):
    lines = []
    for kind, *content in blocks:
        if kind == "h":
            level, text = content
            lines += ["#" * level + " " + text, ""]
        elif kind == "p":
            lines += [content[0], ""]
        elif kind == "list":
            lines += [f"- {item}" for item in content[0]] + [""]
        elif kind == "table":
            df = content[0]
            lines.append("| " + " | ".join(map(str, df.columns)) + " |")
            lines.append("|" + "---|" * len(df.columns))
            for row in df.itertuples(index=False):
                lines.append("| " + " | ".join(_fmt(v) for v in row) + " |")
            lines.append("")
        elif kind == "fig":
            rel, caption = content
            lines += [f"![{caption}]({rel})", "", f"*{caption}*", ""]
    return "\n".join(lines)


_CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:90%}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}th{background:#f3f3f3}
img{max-width:100%}figcaption{font-style:italic;margin-bottom:2em}"""


def to_html(blocks, folder, title):
    parts = [
        "<!DOCTYPE html>",
        f'<html lang="en"><head><meta charset="utf-8"><title>{html.escape(title)}</title>',
        f"<style>{_CSS}</style></head><body>",
    ]
    for kind, *content in blocks:
        if kind == "h":
            level, text = content
            parts.append(f"<h{level}>{html.escape(text)}</h{level}>")
        elif kind == "p":
            parts.append(f"<p>{html.escape(content[0])}</p>")
        elif kind == "list":
            items = "".join(f"<li>{html.escape(i)}</li>" for i in content[0])
            parts.append(f"<ul>{items}</ul>")
        elif kind == "table":
            df = content[0].map(_fmt) if hasattr(content[0], "map") else content[0]
            parts.append(df.to_html(index=False, border=0, escape=True))
        elif kind == "fig":
            rel, caption = content
            with open(os.path.join(folder, rel), "rb") as f:
                data = base64.b64encode(f.read()).decode("ascii")
            parts.append(
                f'<figure><img alt="{html.escape(caption)}" '
                f'src="data:image/png;base64,{data}">'
                f"<figcaption>{html.escape(caption)}</figcaption></figure>"
            )
    parts.append("</body></html>")
    return "\n".join(parts)
