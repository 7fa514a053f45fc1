"""The report's summary: what was reproduced, what was not, what is new.

Every sentence is built from the study's results (its comparisons, claims
and trials); nothing here is a number of its own.
"""

from __future__ import annotations

from ._claims import paper_claims
from ._cusp import cusp_verdict
from ._render import fmt
from ._settings import ROBOT_RANGES, TARGETS, UNITS


def _comparison(comps, split, protocol, target):
    for c in comps:
        if (c["split"], c["protocol"], c["target"]) == (split, protocol, target):
            return c
    return None


def _learned(c):
    s = c["success"]
    return f"QANN learned it in {s['k_a']} and CANN in {s['k_b']} of {s['n']} trials"


def _arm_sentence(comps, split, protocol, words):
    """One sentence on one arm's two targets, or None when it did not run."""
    parts = []
    for t in TARGETS:
        c = _comparison(comps, split, protocol, t)
        if c is not None:
            parts.append(f"{t}: {c['outcome']} ({_learned(c)})")
    if not parts:
        return None
    return f"{words}: " + "; ".join(parts) + "."


def _claims_sentence(claims):
    out = []
    for status in ("reproduced", "not reproduced", "not testable here"):
        sub = claims[claims.status == status]
        if sub.empty:
            continue
        names = "; ".join(f"{r.claim} ({r.protocol})" for r in sub.itertuples())
        out.append(f"{status.capitalize()} ({len(sub)} of {len(claims)}): {names}.")
    return out


def _seeds_sentence(comps, settings, protocol):
    """Whether the verdicts agree across the swarm seeds."""
    if settings.swarm_seeds < 2:
        return None
    words = []
    for t in TARGETS:
        outcomes = [
            c["outcome"]
            for k in range(settings.swarm_seeds)
            if (
                c := _comparison(
                    comps, settings.random_split(swarm_seed=k), protocol, t
                )
            )
        ]
        if not outcomes:
            continue
        same = len(set(outcomes)) == 1
        words.append(
            f"{t} is "
            + ("the same at every seed" if same else "not: " + " / ".join(outcomes))
        )
    if not words:
        return None
    return (
        f"Across the {settings.swarm_seeds} swarm seeds ({protocol} protocol) "
        "the verdict on " + "; on ".join(words) + "."
    )


def _noise_sentence(trials):
    rows = trials[(trials.split == "noise") & (trials.noise_mm == 0)]
    if rows.empty:
        return None
    means = rows.groupby("network")["val_rmse_mass"].mean()
    best_net = min((means[n], n) for n in ("QANN", "CANN") if n in means)
    if "LS-cmd" not in means:
        return None
    return (
        f"Beyond the paper, least squares on the equations of motion, from what "
        f"a robot logs, errs by {fmt(means['LS-cmd'])} kg on noise-free logs, "
        f"against {fmt(best_net[0])} kg for the better network ({best_net[1]}); "
        "the noise sweep and the robustness section show where each holds up."
    )


def _cusp_sentence(results):
    """What the test of QANN's residual spike found, per target."""
    if results.cusp is None:
        return None
    rows = results.cusp["rows"]
    words = []
    for t in TARGETS:
        r = [row for row in rows if row["target"] == t]
        if len(r) < 3:
            continue
        words.append(
            f"{t} {fmt(r[0]['rmse'])} {UNITS[t]} with its Q-Linear output "
            f"against {fmt(r[2]['rmse'])} {UNITS[t]} with a linear one"
        )
    verdicts = cusp_verdict(rows, ROBOT_RANGES)
    if not words:
        return None
    return (
        "QANN's training error under the standardised protocol (trial 0): "
        + "; ".join(words)
        + ". "
        + " ".join(v.split(" (", 1)[0].capitalize() + "." for v in verdicts)
    )


def summary_points(results):
    """The summary's bullets, from the results."""
    s = results.settings
    comps = results.comparisons
    claims = paper_claims(results.trials, comps, s)
    points = _claims_sentence(claims)
    main = s.random_split()
    arms = [
        (main, p, f"On the randomised splits under the {p} protocol")
        for p in s.protocols
    ]
    arms.append(
        (
            s.random_split(table3=True),
            "paper",
            "At the paper's own Table 3 learning rates",
        )
    )
    arms += [
        ("50/21", p, f"On the 50/21 trials under the {p} protocol") for p in s.protocols
    ]
    for split, protocol, words in arms:
        sentence = _arm_sentence(comps, split, protocol, words)
        if sentence:
            points.append(sentence)
    for protocol in s.protocols:
        sentence = _seeds_sentence(comps, s, protocol)
        if sentence:
            points.append(sentence)
    for sentence in (_noise_sentence(results.trials), _cusp_sentence(results)):
        if sentence:
            points.append(sentence)
    return points
