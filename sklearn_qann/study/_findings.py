"""The report's findings beyond the verdicts: the learning curve, the tuned
value's fragility and what the numbers mean for the paper's claims.

Pure functions of ``trials.csv`` (a DataFrame), the search records and the
comparisons; each returns a table (DataFrame) or sentences.
"""

from __future__ import annotations

import math

import pandas as pd

from ._report import _fmt, _pm, better, collapsed_counts, compare
from ._statistics import crossover
from ._trials import TARGETS, UNITS, is_main_random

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
        & (trials.trial < settings["learning_trials"])
        & (trials.n_train == settings["n_train"])
    ]
    if settings["n_train"] in settings["learning_sizes"]:
        rows = pd.concat([rows, full], ignore_index=True)
    return rows


def learning_table(trials, settings):
    """Validation RMSE of both networks per protocol, size and target."""
    rows = learning_rows(trials, settings)
    out = []
    for protocol in settings["protocols"]:
        for size in sorted(rows.n_train.unique()):
            sub = rows[(rows.protocol == protocol) & (rows.n_train == size)]
            if sub.empty:
                continue
            for t in TARGETS:
                c = compare(sub, t, n_train=int(size), n_test=settings["n_val"])
                q, k = sub[sub.network == "QANN"], sub[sub.network == "CANN"]
                out.append(
                    {
                        "protocol": protocol,
                        "training robots": int(size),
                        "target": f"{t} [{UNITS[t]}]",
                        "QANN": _pm(
                            q[f"val_rmse_{t}"].mean(), q[f"val_rmse_{t}"].std()
                        ),
                        "CANN": _pm(
                            k[f"val_rmse_{t}"].mean(), k[f"val_rmse_{t}"].std()
                        ),
                        "QANN - CANN [95 % CI]": (
                            f"{_fmt(c['mean_diff'])} "
                            f"[{_fmt(c['ci_low'])}, {_fmt(c['ci_high'])}]"
                        ),
                        "p": c["p"],
                        "verdict": better(c),
                        "QANN wins": f"{c['wins_a']}/{c['n']}",
                        "collapsed QANN / CANN": (
                            f"{c['collapsed'].get('QANN', 0)} / "
                            f"{c['collapsed'].get('CANN', 0)}"
                        ),
                        "mean predictor": c["floor"],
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
    for protocol in settings["protocols"]:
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


def fragility_table(trials, searches, split_searches, settings):
    """Each tuned learning rate of the paper protocol and its trials' fate.

    One row per network and fitness: the paper's (one hold-out split and
    one seed) and, when the study ran it, the mean over ``search_splits``
    hold-out splits; with the swarm's steps and the trials at that value
    (the randomised splits): collapsed fits and validation RMSE.
    """
    out = []
    for network in ("QANN", "CANN"):
        pairs = [(searches.get(("paper", network)), 1)]
        if network in split_searches:
            pairs.append((split_searches[network], split_searches[network]["splits"]))
        for record, splits in pairs:
            if record is None:
                continue
            label = f"{settings['n_train']}/{settings['n_val']} random"
            if splits > 1:
                label += f", {splits}-split fitness"
            sub = trials[
                (trials.split == label)
                & (trials.protocol == "paper")
                & (trials.network == network)
            ]
            if sub.empty:
                continue
            n = len(sub)
            row = {
                "network": network,
                "fitness": "one split (the paper's)"
                if splits == 1
                else f"mean over {splits} splits",
                "learning rate": record["best_value"],
                "swarm steps": record.get("n_steps", len(record["convergence_curve"])),
                "candidates collapsed": f"{record['n_collapsed']}/{len(record['scores'])}",
                "trials": n,
            }
            for t in TARGETS:
                k = collapsed_counts(sub, t).get(network, 0)
                row[f"collapsed {t}"] = f"{k}/{n} ({100 * k / n:.0f} %)"
                row[f"validation {t} [{UNITS[t]}]"] = _pm(
                    sub[f"val_rmse_{t}"].mean(), sub[f"val_rmse_{t}"].std()
                )
            out.append(row)
    return pd.DataFrame(out)


# ------------------------------------------------------------ paper's claims


def _find(comps, split, protocol, target):
    for c in comps:
        if c["split"] == split and c["protocol"] == protocol and c["target"] == target:
            return c
    return None


def _status(ok, testable=True):
    if not testable:
        return "not testable here"
    return "reproduced" if ok else "not reproduced"


def paper_claims(trials, comps, settings):
    """Each claim of the paper's conclusion against this study's numbers.

    Tested under the paper protocol on the randomised splits (the paper's
    setting), with the standardised protocol's answer beside it. Returns a
    DataFrame: claim, the paper's numbers, ours, status and the test.
    """
    split = f"{settings['n_train']}/{settings['n_val']} random"
    rows = trials[trials.split == split]
    out = []
    for protocol in settings["protocols"]:
        sub = rows[rows.protocol == protocol]
        if sub.empty:
            continue
        q, c = sub[sub.network == "QANN"], sub[sub.network == "CANN"]
        inertia = _find(comps, split, protocol, "inertia")
        mass = _find(comps, split, protocol, "mass")

        # 1. Training RMSE for mass, 0.0031 -> 0.0028 kg.
        tq, tc = q.train_rmse_mass.mean(), c.train_rmse_mass.mean()
        lower = (
            q.set_index("trial").train_rmse_mass < c.set_index("trial").train_rmse_mass
        ).sum()
        out.append(
            {
                "protocol": protocol,
                "claim": "QANN trains mass to a lower RMSE than CANN",
                "paper": "0.0028 against 0.0031 kg (-9.7 %)",
                "this study": f"{_fmt(tq)} against {_fmt(tc)} kg "
                f"({100 * (tq - tc) / tc:+.0f} %), QANN lower in {lower} of {len(q)}",
                "status": _status(tq < tc and lower > len(q) / 2),
                "test": "QANN's mean training RMSE lower, and lower in most trials",
            }
        )
        # 2. Validation RMSE for inertia, 0.125 -> 0.0195 kg m^2.
        if inertia is not None:
            learned = inertia["mean_a"] < inertia["floor"]
            ok = better(inertia) == "QANN better" and learned
            why = (
                f"QANN significantly lower and below the mean predictor "
                f"({inertia['floor']:.3g} kg m^2); p = {inertia['p']:.2g}"
            )
            if not learned:
                why += "; QANN learned nothing on inertia"
            out.append(
                {
                    "protocol": protocol,
                    "claim": "QANN validates inertia far better than CANN",
                    "paper": "0.0195 against 0.125 kg m^2 (-84.4 %)",
                    "this study": f"{_fmt(inertia['mean_a'])} against "
                    f"{_fmt(inertia['mean_b'])} kg m^2 ({inertia['pct_diff']:+.0f} %)",
                    "status": _status(ok),
                    "test": why,
                }
            )
        # 3. "Consistently outperformed": QANN wins nearly every trial.
        if mass is not None and inertia is not None:
            wins = [mass["wins_a"], inertia["wins_a"]]
            n = min(mass["n"], inertia["n"])
            out.append(
                {
                    "protocol": protocol,
                    "claim": "QANN consistently outperforms CANN over 100 trials",
                    "paper": 'every trial ("consistently")',
                    "this study": f"QANN lower in {wins[0]} (mass) and {wins[1]} "
                    f"(inertia) of {n} trials",
                    "status": _status(min(wins) >= 0.9 * n),
                    "test": "QANN lower in at least 90 % of the trials on both targets",
                }
            )
        # 4. Faster convergence.
        eq = [q[f"epochs_to_r2_99_{t}"] for t in TARGETS]
        ec = [c[f"epochs_to_r2_99_{t}"] for t in TARGETS]
        reached = [e.notna().mean() > 0.5 for e in eq + ec]
        faster = all(a.median() < b.median() for a, b in zip(eq, ec))
        out.append(
            {
                "protocol": protocol,
                "claim": "QANN converges faster",
                "paper": "Fig. 7, no number",
                "this study": "median epochs to a training R^2 of 0.99, QANN / "
                "CANN: "
                + ", ".join(
                    f"{t} {_fmt(a.median())} / {_fmt(b.median())}"
                    for t, a, b in zip(TARGETS, eq, ec)
                ),
                "status": _status(faster, testable=all(reached)),
                "test": "QANN's median lower on both targets"
                + (
                    "; needs both networks to reach R^2 0.99 in most trials"
                    if not all(reached)
                    else ""
                ),
            }
        )
        # 5. Better stability: a smaller spread over the trials.
        sq = [q[f"val_rmse_{t}"].std() for t in TARGETS]
        sc = [c[f"val_rmse_{t}"].std() for t in TARGETS]
        out.append(
            {
                "protocol": protocol,
                "claim": "QANN is more stable (less spread over trials)",
                "paper": "no number",
                "this study": "sd of validation RMSE, QANN / CANN: "
                + ", ".join(
                    f"{t} {_fmt(a)} / {_fmt(b)}" for t, a, b in zip(TARGETS, sq, sc)
                ),
                "status": _status(all(a < b for a, b in zip(sq, sc))),
                "test": "QANN's sd lower on both targets",
            }
        )
    return pd.DataFrame(out)


def claims_summary(claims):
    """One sentence per protocol: how many claims held."""
    out = []
    for protocol, sub in claims.groupby("protocol", sort=False):
        counts = sub.status.value_counts()
        parts = [
            f"{counts.get(s, 0)} {s}"
            for s in ("reproduced", "not reproduced", "not testable here")
            if counts.get(s, 0)
        ]
        out.append(
            f"{protocol} protocol: of the paper's {len(sub)} claims, "
            + ", ".join(parts)
            + "."
        )
    return out
