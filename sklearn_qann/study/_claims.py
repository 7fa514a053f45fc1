"""What the numbers mean for the paper's claims, one claim at a time.

The paper's conclusion claims that QANN consistently outperformed CANN:
lower training RMSE for mass, a far lower validation RMSE for inertia,
faster convergence and better stability. :func:`paper_claims` tests each on
the randomised splits (the paper's setting), per protocol.
"""

from __future__ import annotations

import pandas as pd

from ._comparisons import outcome
from ._render import fmt
from ._settings import ROBOT_RANGES, TARGETS, UNITS
from ._tables import PAPER_TABLE4


def _find(comps, split, protocol, target):
    for c in comps:
        if c["split"] == split and c["protocol"] == protocol and c["target"] == target:
            return c
    return None


def _status(ok, testable=True):
    if not testable:
        return "not testable here"
    return "reproduced" if ok else "not reproduced"


def _training_claim(q, c):
    """1. Training RMSE for mass, 0.0031 -> 0.0028 kg."""
    tq, tc = q.train_rmse_mass.mean(), c.train_rmse_mass.mean()
    lower = (
        q.set_index("trial").train_rmse_mass < c.set_index("trial").train_rmse_mass
    ).sum()
    return {
        "claim": "QANN trains mass to a lower RMSE than CANN",
        "paper": "0.0028 against 0.0031 kg (-9.7 %)",
        "this study": f"{fmt(tq)} against {fmt(tc)} kg "
        f"({100 * (tq - tc) / tc:+.0f} %), QANN lower in {lower} of {len(q)}",
        "status": _status(tq < tc and lower > len(q) / 2),
        "test": "QANN's mean training RMSE lower, and lower in most trials",
    }


def _qann_ahead(c):
    """Whether a comparison's verdict favours QANN and QANN mostly learned."""
    words = outcome(c)
    ahead = "QANN learns more often" in words or words.startswith("QANN better")
    return ahead and c["success"]["rate_a"] >= 0.5 and "CANN" not in words


def _learned_words(c):
    s = c["success"]
    return f"learned in {s['k_a']} (QANN) and {s['k_b']} (CANN) of {s['n']} trials"


def _inertia_claim(inertia):
    """2. Validation RMSE for inertia, 0.125 -> 0.0195 kg m^2."""
    return {
        "claim": "QANN validates inertia far better than CANN",
        "paper": "0.0195 against 0.125 kg m^2 (-84.4 %)",
        "this study": f"{outcome(inertia)}: {_learned_words(inertia)}; mean "
        f"{fmt(inertia['mean_a'])} against {fmt(inertia['mean_b'])} kg m^2",
        "status": _status(_qann_ahead(inertia)),
        "test": "QANN learns inertia in most trials, and more often than CANN "
        "or with a lower error where both learn (Holm-corrected)",
    }


def _grid_claim(mass, inertia):
    """The paper's other configuration: 50 training and 21 validation robots."""
    return {
        "claim": "QANN validates better on the 50/21 configuration",
        "paper": "stated for 50 training and 21 validation robots, no number",
        "this study": f"mass: {outcome(mass)}; inertia: {outcome(inertia)}",
        "status": _status(_qann_ahead(mass) and _qann_ahead(inertia)),
        "test": "the verdict favours QANN on both targets",
    }


def _overfitting_claim(q, c):
    """The paper: CANN overfits (validation error above training error)."""
    ratios = {
        name: [
            (sub[f"val_rmse_{t}"] / sub[f"train_rmse_{t}"]).median() for t in TARGETS
        ]
        for name, sub in (("QANN", q), ("CANN", c))
    }
    ok = all(b > max(1.1, a) for a, b in zip(ratios["QANN"], ratios["CANN"]))
    return {
        "claim": "CANN overfits, QANN generalises",
        "paper": "CANN shows overfitting tendencies; its own inertia "
        "numbers are 0.18 training and 0.125 validation kg m^2",
        "this study": "median validation / training RMSE, QANN / CANN: "
        + ", ".join(
            f"{t} {a:.3g} / {b:.3g}"
            for t, a, b in zip(TARGETS, ratios["QANN"], ratios["CANN"])
        ),
        "status": _status(ok),
        "test": "CANN's validation error above its training error by more than "
        "10 % and by more than QANN's, on both targets",
    }


def _consistency_claim(mass, inertia):
    """3. "Consistently outperformed": QANN wins nearly every trial."""
    wins = [mass["wins_a"], inertia["wins_a"]]
    n = min(mass["n"], inertia["n"])
    return {
        "claim": "QANN consistently outperforms CANN over 100 trials",
        "paper": 'every trial ("consistently")',
        "this study": f"QANN lower in {wins[0]} (mass) and {wins[1]} "
        f"(inertia) of {n} trials",
        "status": _status(min(wins) >= 0.9 * n),
        "test": "QANN lower in at least 90 % of the trials on both targets",
    }


def _convergence_claim(q, c, protocol="paper"):
    """4. Faster convergence: fewer epochs to a training R^2 of 0.99."""
    eq = [q[f"epochs_to_r2_99_{t}"] for t in TARGETS]
    ec = [c[f"epochs_to_r2_99_{t}"] for t in TARGETS]
    reached = [e.notna().mean() > 0.5 for e in eq + ec]
    faster = all(a.median() < b.median() for a, b in zip(eq, ec))
    return {
        "claim": "QANN converges faster",
        "paper": "Fig. 7, no number",
        "this study": f"median {'epochs' if protocol == 'paper' else 'L-BFGS iterations'}"
        " to a training R^2 of 0.99, QANN / "
        "CANN: "
        + ", ".join(
            f"{t} {fmt(a.median())} / {fmt(b.median())}"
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


def _stability_claim(q, c):
    """5. Better stability: a smaller spread over the trials."""
    sq = [q[f"val_rmse_{t}"].std() for t in TARGETS]
    sc = [c[f"val_rmse_{t}"].std() for t in TARGETS]
    return {
        "claim": "QANN is more stable (less spread over trials)",
        "paper": "no number",
        "this study": "sd of validation RMSE, QANN / CANN: "
        + ", ".join(f"{t} {fmt(a)} / {fmt(b)}" for t, a, b in zip(TARGETS, sq, sc)),
        "status": _status(all(a < b for a, b in zip(sq, sc))),
        "test": "QANN's sd lower on both targets",
    }


def paper_claims(trials, comps, settings):
    """Each claim of the paper's conclusion against this study's numbers.

    Parameters
    ----------
    trials : DataFrame
        ``trials.csv``.
    comps : list of dict
        The comparisons (:func:`~sklearn_qann.study._comparisons.comparisons`).
    settings : StudySettings
        Its protocols and randomised splits.

    Returns
    -------
    claims : DataFrame
        One row per protocol and claim: protocol, claim, the paper's
        numbers, ours, status and the test. A claim that needs a
        comparison the study did not make is left out.
    """
    split = settings.random_split()
    rows = trials[trials.split == split]
    out = []
    for protocol in settings.protocols:
        sub = rows[rows.protocol == protocol]
        if sub.empty:
            continue
        q, c = sub[sub.network == "QANN"], sub[sub.network == "CANN"]
        inertia = _find(comps, split, protocol, "inertia")
        mass = _find(comps, split, protocol, "mass")
        claims = [_training_claim(q, c)]
        if inertia is not None:
            claims.append(_inertia_claim(inertia))
        if mass is not None and inertia is not None:
            claims.append(_consistency_claim(mass, inertia))
        claims += [
            _convergence_claim(q, c, protocol),
            _stability_claim(q, c),
            _overfitting_claim(q, c),
        ]
        grid = [_find(comps, "50/21", protocol, t) for t in TARGETS]
        if None not in grid:
            claims.append(_grid_claim(*grid))
        out += [{"protocol": protocol, **claim} for claim in claims]
    return pd.DataFrame(out)


def _uniform_sd(low, high):
    """The mean predictor's RMSE on a uniform range: its sd."""
    return (high - low) / 12**0.5


def paper_floor_check():
    """The paper's own errors against predicting the mean of its ranges.

    Returns
    -------
    rows : DataFrame
        One row per published number: network, what it is, the number, the
        mean predictor's RMSE on the paper's range (the uniform's sd) and
        the ratio; a ratio above 1 is worse than predicting the mean.
    """
    rows = []
    for (network, t), numbers in PAPER_TABLE4.items():
        floor = _uniform_sd(*ROBOT_RANGES[t])
        for what, value in (
            ("training, epoch 5000", numbers["train"][5000]),
            ("validation", numbers["val"]),
        ):
            rows.append(
                {
                    "network": network,
                    "target": f"{t} [{UNITS[t]}]",
                    "paper's RMSE": f"{what}: {value:g}",
                    "mean predictor": floor,
                    "ratio": value / floor,
                    "reading": "worse than predicting the mean"
                    if value > floor
                    else f"R^2 = {1 - (value / floor) ** 2:.2f}",
                }
            )
    return pd.DataFrame(rows)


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
