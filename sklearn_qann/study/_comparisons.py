"""QANN against CANN on the rows of ``trials.csv``: the paired comparisons.

Each comparison is a :func:`~sklearn_qann.study._statistics.paired_comparison`
of validation RMSE over the trials of one split, protocol and target, with
the collapsed fits and the mean predictor's error beside it.
"""

from __future__ import annotations

import math

from ._robustness import SPLIT as ROBUSTNESS
from ._settings import NETWORKS, TARGETS, UNITS, is_randomised
from ._statistics import ALPHA, paired_comparison, verdict

#: Splits of trials.csv that are sections of their own, not comparisons.
OWN_SECTIONS = ("noise", "learning", ROBUSTNESS)


def collapsed_counts(sub, target):
    """Trials per network whose ``target`` output collapsed to a constant."""
    column = f"collapsed_{target}"
    if column not in sub:
        return {}
    flags = sub[column].fillna(False).astype(bool)
    return {n: int(flags[sub.network == n].sum()) for n in NETWORKS}


def compare(sub, target, n_train=None, n_test=None):
    """Paired QANN - CANN comparison of ``target`` over the trials in ``sub``.

    Parameters
    ----------
    sub : DataFrame
        Rows of ``trials.csv``: one per trial and network.
    target : {"mass", "inertia"}
        The validation RMSE compared.
    n_train, n_test : int or None, default=None
        Randomised splits' sizes (the corrected resampled t-test); None: a
        fixed split.

    Returns
    -------
    comparison : dict
        :func:`~sklearn_qann.study._statistics.paired_comparison`'s result
        with ``collapsed`` (:func:`collapsed_counts`) and ``floor`` (the
        mean predictor's mean validation RMSE).
    """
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
        :func:`compare`'s results with ``split``, ``protocol``, ``target``
        and ``verdict`` (the sentence), in the order of ``trials``.
    """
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
                    n_train=settings.n_train if randomised else None,
                    n_test=settings.n_val if randomised else None,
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
