"""The report's findings beyond the verdicts: the learning curve, the tuned
value's fragility and the robustness section's sentences.

Pure functions of ``trials.csv`` (a DataFrame), the search records and the
settings; each returns a table (DataFrame) or sentences.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ._comparisons import better, collapsed_counts, compare
from ._render import fmt, pm
from ._robustness import CONDITIONS
from ._settings import NETWORKS, TARGETS, UNITS, is_main_random
from ._statistics import crossover
from ._tables import robustness_rows

# ------------------------------------------------------------ learning curve


def learning_rows(trials, settings):
    """The learning curve's rows: its own sizes and the full randomised split.

    The curve's largest size, when it is ``n_train``, is the randomised
    split's trials themselves (the first ``learning_trials`` of them).
    """
    rows = trials[trials.split == "learning"]
    if rows.empty:
        return rows
    full = trials[
        trials.split.map(is_main_random)
        & (trials.trial < settings.learning_trials)
        & (trials.n_train == settings.n_train)
    ]
    if settings.n_train in settings.learning_sizes:
        rows = pd.concat([rows, full], ignore_index=True)
    return rows


def _learning_row(protocol, size, t, sub, c):
    """One row of :func:`learning_table`: ``c`` compares ``sub``'s networks."""
    q, k = sub[sub.network == "QANN"], sub[sub.network == "CANN"]
    return {
        "protocol": protocol,
        "training robots": int(size),
        "target": f"{t} [{UNITS[t]}]",
        "QANN": pm(q[f"val_rmse_{t}"].mean(), q[f"val_rmse_{t}"].std()),
        "CANN": pm(k[f"val_rmse_{t}"].mean(), k[f"val_rmse_{t}"].std()),
        "QANN - CANN [95 % CI]": (
            f"{fmt(c['mean_diff'])} [{fmt(c['ci_low'])}, {fmt(c['ci_high'])}]"
        ),
        "p": c["p"],
        "verdict": better(c),
        "QANN wins": f"{c['wins_a']}/{c['n']}",
        "collapsed QANN / CANN": (
            f"{c['collapsed'].get('QANN', 0)} / {c['collapsed'].get('CANN', 0)}"
        ),
        "mean predictor": c["floor"],
    }


def learning_table(trials, settings):
    """Validation RMSE of both networks per protocol, size and target."""
    rows = learning_rows(trials, settings)
    out = []
    for protocol in settings.protocols:
        for size in sorted(rows.n_train.unique()):
            sub = rows[(rows.protocol == protocol) & (rows.n_train == size)]
            if sub.empty:
                continue
            for t in TARGETS:
                c = compare(sub, t, n_train=int(size), n_test=settings.n_val)
                out.append(_learning_row(protocol, size, t, sub, c))
    return pd.DataFrame(out)


def learning_crossovers(trials, settings):
    """Per protocol and target: where QANN and CANN trade places, if they do.

    Returns a list of dicts with ``protocol``, ``target``, ``sizes`` and the
    :func:`~sklearn_qann.study._statistics.crossover` result (bootstrap
    over the paired trials, the same trial resampled at every size).
    """
    rows = learning_rows(trials, settings)
    out = []
    for protocol in settings.protocols:
        sub = rows[rows.protocol == protocol]
        if sub.empty:
            continue
        sizes = sorted(sub.n_train.unique())
        for t in TARGETS:
            table = sub.pivot_table(
                index="trial",
                columns=["network", "n_train"],
                values=f"val_rmse_{t}",
                aggfunc="first",
            )
            try:
                a = table["QANN"].reindex(columns=sizes).to_numpy()
                b = table["CANN"].reindex(columns=sizes).to_numpy()
            except KeyError:
                continue
            res = crossover(sizes, a, b)
            res.update(protocol=protocol, target=t, sizes=[int(n) for n in sizes])
            out.append(res)
    return out


def learning_findings(trials, settings):
    """One sentence per protocol and target on where the networks cross."""
    out = []
    for r in learning_crossovers(trials, settings):
        lo, hi = r["sizes"][0], r["sizes"][-1]
        head = f"{r['protocol']} protocol, validation {r['target']} RMSE"
        first, then = ("QANN", "CANN") if r["sign_before"] < 0 else ("CANN", "QANN")
        if math.isnan(r["size"]):
            lower = "QANN" if r["sign_before"] < 0 else "CANN"
            out.append(
                f"{head}: no crossover between {lo} and {hi} training robots: "
                f"{lower} has the lower mean at every size "
                f"({100 * r['fraction']:.0f} % of bootstrap resamples of the "
                "trials cross somewhere in the range)."
            )
            continue
        interval = (
            f"95 % bootstrap interval [{r['low']:.0f}, {r['high']:.0f}] over the "
            f"{100 * r['fraction']:.0f} % of resamples of the trials that cross"
        )
        out.append(
            f"{head}: {first} has the lower mean below about {r['size']:.0f} "
            f"training robots and {then} above ({interval})."
        )
    return out


# ----------------------------------------------------------------- fragility


def fragility_table(trials, searches, settings):
    """Each tuned learning rate of the paper protocol and its trials' fate.

    One row per network and fitness: the paper's (one hold-out split and
    one seed) and, when the study ran it, the mean over ``search_splits``
    hold-out splits; with the swarm's steps and the trials at that value
    (the randomised splits): collapsed fits and validation RMSE.

    Parameters
    ----------
    trials : DataFrame
        ``trials.csv``.
    searches : dict of SearchKey to dict
        Every search's record.
    settings : StudySettings
        Names the randomised splits.

    Returns
    -------
    table : DataFrame
        Empty when the paper protocol did not run.
    """
    out = []
    for network in NETWORKS:
        for key, record in searches.items():
            if key.protocol != "paper" or key.network != network:
                continue
            sub = trials[
                (trials.split == settings.random_split(key.splits))
                & (trials.protocol == "paper")
                & (trials.network == network)
            ]
            if sub.empty:
                continue
            out.append(_fragility_row(key, record, sub))
    return pd.DataFrame(out)


def _fragility_row(key, record, sub):
    """One row of :func:`fragility_table`: ``sub`` are the search's trials."""
    n = len(sub)
    row = {
        "network": key.network,
        "fitness": "one split (the paper's)"
        if key.splits == 1
        else f"mean over {key.splits} splits",
        "learning rate": record["best_value"],
        "swarm steps": record.get("n_steps", len(record["convergence_curve"])),
        "candidates collapsed": f"{record['n_collapsed']}/{len(record['scores'])}",
        "trials": n,
    }
    for t in TARGETS:
        k = collapsed_counts(sub, t).get(key.network, 0)
        row[f"collapsed {t}"] = f"{k}/{n} ({100 * k / n:.0f} %)"
        row[f"validation {t} [{UNITS[t]}]"] = pm(
            sub[f"val_rmse_{t}"].mean(), sub[f"val_rmse_{t}"].std()
        )
    return row


# ---------------------------------------------------------------- robustness


def _times(ratio):
    """A ratio in words: two significant digits, no exponent."""
    if not np.isfinite(ratio) or ratio <= 0:
        return fmt(float(ratio))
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
    """The robustness section's sentences, from each condition's mean RMSE.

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
    for network in NETWORKS:
        ref, mis, rnd = (means.get((network, "paper", *c)) for c in CONDITIONS)
        if ref is None or mis is None or rnd is None:
            continue
        out.append(_mismatch_finding(network, ref, mis, rnd))
        rich_mis = means.get((network, "rich", "nominal", "mismatched"))
        rich_rnd = means.get((network, "rich", "randomised", "mismatched"))
        if rich_mis is not None and rich_rnd is not None:
            n_features = int(rows[rows.features == "rich"].n_features.max())
            out.append(_rich_finding(network, n_features, rich_mis, rich_rnd, rnd))
    return out
