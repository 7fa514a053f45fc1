"""The report's findings beyond the verdicts: the learning curve, the tuned
value's fragility and the robustness section's sentences.

Pure functions of ``trials.csv`` (a DataFrame), the search records and the
settings; each returns a table (DataFrame) or sentences.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..networks import PAPER_LEARNING_RATES
from ._comparisons import compare, design_of, outcome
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


def learning_comparisons(trials, settings):
    """QANN against CANN at each training size of the learning curve.

    Each size's trials are compared like a verdict's
    (:func:`~sklearn_qann.study._comparisons.compare`), by the test of their
    design (:func:`~sklearn_qann.study._comparisons.design_of`: at small
    sizes the trials' training sets hardly overlap).

    Returns
    -------
    comparisons : list of dict
        :func:`~sklearn_qann.study._comparisons.compare` results with
        ``protocol``, ``size`` and ``target``; the plotted difference is
        the ``conditional`` one (``mean_diff``, ``ci_low``, ``ci_high``
        and ``n`` copied to the top level of each dict for the figure).
    """
    rows = learning_rows(trials, settings)
    out = []
    if rows.empty:
        return out
    for protocol in settings.protocols:
        for size in sorted(rows.n_train.unique()):
            sub = rows[(rows.protocol == protocol) & (rows.n_train == size)]
            if sub.empty:
                continue
            for t in TARGETS:
                c = compare(sub, t, design_of("learning", settings, int(size)))
                c.update(protocol=protocol, size=int(size), target=t)
                c["all"] = {k: c[k] for k in ("mean_diff", "ci_low", "ci_high", "n")}
                c.update({k: c["conditional"][k] for k in c["all"]})
                out.append(c)
    return out


def learning_table(comps):
    """The learning curve's table: one row per protocol, size and target."""
    out = []
    for c in comps:
        s, cond, t = c["success"], c["conditional"], c["target"]
        out.append(
            {
                "protocol": c["protocol"],
                "training robots": c["size"],
                "target": f"{t} [{UNITS[t]}]",
                "learned QANN / CANN": f"{s['k_a']} / {s['k_b']} of {s['n']}",
                "QANN - CANN where both learned [95 % CI]": (
                    f"{fmt(cond['mean_diff'])} [{fmt(cond['ci_low'])}, "
                    f"{fmt(cond['ci_high'])}]"
                    if cond["n"] >= 2
                    else "-"
                ),
                "test": cond["test"],
                "p (Holm)": cond.get("p_holm", cond["p"]),
                "verdict": outcome(c),
            }
        )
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


def _value_sources(searches, settings):
    """``(protocol, network, source, value, split)`` of every value the
    randomised trials ran at: each swarm seed's, the multi-split fitness's
    and the paper's Table 3 rate."""
    out = []
    for key, record in searches.items():
        if key.size:
            continue
        source = (
            f"swarm seed {key.seed}"
            if key.splits == 1
            else f"swarm over {key.splits} splits"
            + (f" and {key.seeds} network seeds" if key.seeds > 1 else "")
        )
        split = settings.random_split(
            key.splits, fitness_seeds=key.seeds, swarm_seed=key.seed
        )
        out.append((key.protocol, key.network, source, record["best_value"], split))
    if "paper" in settings.protocols:
        out += [
            (
                "paper",
                network,
                "the paper's Table 3",
                PAPER_LEARNING_RATES[network],
                settings.random_split(table3=True),
            )
            for network in NETWORKS
        ]
    return out


def fragility_table(trials, searches, settings):
    """Each value the randomised trials ran at, and how they fared.

    One row per protocol, network and value: each swarm seed's, the
    multi-split fitness's when it ran, and the paper's Table 3 learning
    rate; with how often the trials at it learned each target and their
    validation RMSE where they did.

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
    """
    out = []
    sources = sorted(
        _value_sources(searches, settings),
        key=lambda r: (r[0] != "paper", NETWORKS.index(r[1])),
    )
    for protocol, network, source, value, split in sources:
        sub = trials[
            (trials.split == split)
            & (trials.protocol == protocol)
            & (trials.network == network)
        ]
        if sub.empty:
            continue
        row = {
            "protocol, network": f"{protocol}, {network}",
            "value from": source,
            "value": value,
        }
        for t in TARGETS:
            k = int(sub[f"learned_{t}"].astype(bool).sum())
            row[f"learned {t}"] = f"{k}/{len(sub)}"
        for t in TARGETS:
            done = sub[sub[f"learned_{t}"].astype(bool)][f"val_rmse_{t}"]
            row[f"validation {t} where learned [{UNITS[t]}]"] = (
                pm(done.mean(), done.std()) if len(done) else "-"
            )
        out.append(row)
    return pd.DataFrame(out)


def size_penalties(searches):
    """The standardised penalty tuned at each small training size."""
    rows = {}
    for key, record in searches.items():
        if key.size:
            rows.setdefault(key.size, {"training robots": key.size})[
                f"{key.network} L2 penalty"
            ] = record["best_value"]
    return pd.DataFrame([rows[n] for n in sorted(rows)])


def noise_findings(trials):
    """Least squares over the noise sweep: whether more noise ever helps."""
    rows = trials[(trials.split == "noise") & trials.network.str.startswith("LS")]
    out = []
    for network, sub in rows.groupby("network", sort=False):
        means = sub.groupby("noise_mm")["val_rmse_mass"].mean()
        levels = means.index.to_numpy()
        better = [
            (lo, hi) for lo, hi in zip(levels[:-1], levels[1:]) if means[hi] < means[lo]
        ]
        label = (
            "least squares (logged commands)"
            if network == "LS-cmd"
            else ("least squares (true forces)")
        )
        if better:
            out.append(
                f"{label}: its mass error falls from {fmt(means[better[0][0]])} kg at "
                f"{better[0][0]:g} mm to {fmt(means[better[0][1]])} kg at "
                f"{better[0][1]:g} mm: more noise should never help; its smoothing "
                "does not follow the noise there."
            )
        else:
            out.append(
                f"{label}: its mass error grows with the noise at every step "
                f"({', '.join(f'{fmt(v)} kg at {n:g} mm' for n, v in means.items())})."
            )
    return out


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
