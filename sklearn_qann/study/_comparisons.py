"""QANN against CANN on the rows of ``trials.csv``: the paired comparisons.

Each comparison pairs the two networks over the trials of one split,
protocol and target, in three parts:

- how often each learned the target at all (``learned_<target>``,
  :func:`~sklearn_qann.study._statistics.learned`), compared by McNemar's
  exact test (:func:`~sklearn_qann.study._statistics.paired_success`);
- the validation RMSE over the trials in which both learned, by the test of
  the split's design (:func:`design_of`);
- the validation RMSE over every trial, a description only: where a
  network learns in some trials and fails in others its mean mixes the two.

The verdict (:func:`outcome`) rests on the first two, their p-values
corrected together with every other test of the report (:func:`adjust`).
"""

from __future__ import annotations

import math

import numpy as np

from ._robustness import SPLIT as ROBUSTNESS
from ._settings import NETWORKS, TARGETS, UNITS, is_randomised
from ._statistics import ALPHA, holm, paired_comparison, paired_success, verdict

#: Splits of trials.csv that are sections of their own, not comparisons.
OWN_SECTIONS = ("noise", "learning", ROBUSTNESS)
#: Below this expected share of training robots two trials have in common,
#: training sets count as not overlapping (the learning curve's small sizes).
OVERLAP_MIN = 0.1


def design_of(split, settings, n_train=None):
    """The design of a split's trials and the sizes of its correction.

    Parameters
    ----------
    split : str
        A ``trials.csv`` split label.
    settings : StudySettings
        The randomised splits' ``n_train`` and ``n_val``.
    n_train : int, default=None
        The learning curve's training size (``split == "learning"``).

    Returns
    -------
    design : dict
        ``design`` (a key of
        :data:`~sklearn_qann.study._statistics.DESIGNS`) and, for the
        overlapping design, ``n_train`` and ``n_test``. Randomised splits
        of the pool overlap; the learning curve's first ``n`` robots of each
        trial's training set share about ``n / (n_train + n_val)`` of
        them, which counts as overlapping from :data:`OVERLAP_MIN` on; the
        50/21 trials each draw robots of their own (independent).
    """
    pool = settings.n_train + settings.n_val
    if split == "learning":
        if n_train / pool >= OVERLAP_MIN:
            return {
                "design": "overlapping",
                "n_train": n_train,
                "n_test": settings.n_val,
            }
        return {"design": "independent"}
    if is_randomised(split):
        return {
            "design": "overlapping",
            "n_train": settings.n_train,
            "n_test": settings.n_val,
        }
    return {"design": "independent"}


def collapsed_counts(sub, target):
    """Trials per network whose ``target`` output collapsed to a constant."""
    column = f"collapsed_{target}"
    if column not in sub:
        return {}
    flags = sub[column].fillna(False).astype(bool)
    return {n: int(flags[sub.network == n].sum()) for n in NETWORKS}


def compare(sub, target, design):
    """Paired QANN - CANN comparison of ``target`` over the trials in ``sub``.

    Parameters
    ----------
    sub : DataFrame
        Rows of ``trials.csv``: one per trial and network.
    target : {"mass", "inertia"}
        The validation RMSE compared.
    design : dict
        :func:`design_of`'s result.

    Returns
    -------
    comparison : dict
        :func:`~sklearn_qann.study._statistics.paired_comparison` over every
        trial (the description), with ``success``
        (:func:`~sklearn_qann.study._statistics.paired_success`),
        ``conditional`` (the paired comparison over the trials both
        learned), ``collapsed`` (:func:`collapsed_counts`) and ``floor``
        (the mean predictor's mean validation RMSE).
    """
    q = sub[sub.network == "QANN"].set_index("trial")
    c = sub[sub.network == "CANN"].set_index("trial")
    trials_ = q.index.intersection(c.index)
    a = q.loc[trials_, f"val_rmse_{target}"].to_numpy(dtype=float)
    b = c.loc[trials_, f"val_rmse_{target}"].to_numpy(dtype=float)
    res = paired_comparison(a, b, **design)
    learned_a = q.loc[trials_, f"learned_{target}"].to_numpy(dtype=bool)
    learned_b = c.loc[trials_, f"learned_{target}"].to_numpy(dtype=bool)
    res["success"] = paired_success(learned_a, learned_b)
    both = learned_a & learned_b
    res["conditional"] = paired_comparison(a[both], b[both], **design)
    res["collapsed"] = collapsed_counts(sub, target)
    res["floor"] = float(sub[f"mean_val_rmse_{target}"].mean())
    return res


def comparisons(trials, settings):
    """Paired QANN - CANN validation RMSE per split, protocol and target.

    Parameters
    ----------
    trials : DataFrame
        ``trials.csv``; the splits of :data:`OWN_SECTIONS` are left out.
    settings : StudySettings
        ``n_train`` and ``n_val`` of the randomised splits.

    Returns
    -------
    comparisons : list of dict
        :func:`compare`'s results with ``split``, ``protocol`` and
        ``target``, in the order of ``trials`` (not yet :func:`adjust` ed).
    """
    out = []
    for split in trials.split.unique():
        if split in OWN_SECTIONS:
            continue
        rows = trials[trials.split == split]
        for protocol in rows.protocol.unique():
            sub = rows[rows.protocol == protocol]
            for t in TARGETS:
                res = compare(sub, t, design_of(split, settings))
                res.update(split=split, protocol=protocol, target=t)
                out.append(res)
    return out


def adjust(*families):
    """Holm-correct every test of the comparisons given, as one family.

    Each comparison's ``success`` and ``conditional`` results gain ``p_holm``
    (in place); the number of tests is stored as ``n_tests`` on each.

    Parameters
    ----------
    *families : list of dict
        :func:`compare` results (the verdicts, the learning curve's sizes).

    Returns
    -------
    n_tests : int
        The tests corrected together.
    """
    parts = [
        c[part]
        for family in families
        for c in family
        for part in ("success", "conditional")
    ]
    adjusted = holm([part["p"] for part in parts])
    for part, p in zip(parts, adjusted):
        part["p_holm"] = float(p)
    n_tests = int(np.isfinite([part["p"] for part in parts]).sum())
    for part in parts:
        part["n_tests"] = n_tests
    return n_tests


def outcome(c, alpha=ALPHA):
    """The verdict of one comparison in a few words.

    ``"neither learned"`` when both networks learned in fewer than half the
    trials; otherwise which learned more often (McNemar, Holm-corrected)
    and, over the trials both learned, which has the lower validation RMSE
    (the design's test, Holm-corrected); ``"no difference"`` when neither
    test is significant.
    """
    s, cond = c["success"], c["conditional"]
    if s["n"] < 2:
        return "too few trials"
    if s["rate_a"] < 0.5 and s["rate_b"] < 0.5:
        return "neither learned"
    parts = []
    if s.get("p_holm", s["p"]) < alpha:
        parts.append(
            ("QANN" if s["rate_a"] > s["rate_b"] else "CANN") + " learns more often"
        )
    p = cond.get("p_holm", cond["p"])
    if cond["n"] >= 2 and math.isfinite(p) and p < alpha:
        better = "QANN" if cond["mean_diff"] < 0 else "CANN"
        parts.append(f"{better} better" + (" where both learn" if parts else ""))
    return "; ".join(parts) or "no difference"


def with_verdicts(comps):
    """Each comparison (adjusted) with ``outcome`` and ``verdict`` (the
    sentence), in place; returns ``comps``."""
    for c in comps:
        c["outcome"] = outcome(c)
        c["verdict"] = verdict(
            c,
            target=f"validation {c['target']} RMSE",
            unit=UNITS[c["target"]],
            context=f"{c['protocol']} protocol, {c['split']} split",
            outcome=c["outcome"],
        )
    return comps


def better(c, alpha=ALPHA):
    """The verdict in a few words (:func:`outcome`)."""
    return outcome(c, alpha)
