"""The study's figures: the paper's Figures 3-10 and ours, as PNG files.

Each function draws one figure from the study's results and saves it; none
fits anything; :func:`draw_figures` draws every one of a study. matplotlib
is imported lazily with the non-interactive Agg backend, so a study runs on
a machine without a display.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..networks import activations as act
from ..robot import FEATURE_KINDS, simulate
from ._findings import learning_comparisons, learning_rows
from ._robustness import CONDITIONS
from ._settings import NETWORKS, TARGETS, UNITS, is_main_random, is_randomised
from ._statistics import learned
from ._tables import robustness_rows
from ._trials import LEAST_SQUARES

COLORS = {
    "QANN": "tab:purple",
    "CANN": "tab:green",
    "LS": "tab:gray",
    "LS-cmd": "tab:brown",
}
#: Least squares apart from the networks: the oracle dotted, open markers;
#: the commands route dash-dotted.
STYLES = {
    "LS": dict(ls=":", marker="s", mfc="none"),
    "LS-cmd": dict(ls="-.", marker="D"),
}


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path):
    # No timestamp in the file: the same study gives the same bytes.
    fig.savefig(path, dpi=90, metadata={"Software": None})
    _plt().close(fig)
    return path


def activations(path):
    """Figures 3-5: each quantum-inspired activation beside its counterpart."""
    plt = _plt()
    z = np.linspace(-4, 4, 401)
    pairs = [("qrelu", "relu"), ("qlinear", "identity"), ("qsigmoid", "logistic")]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.4), sharex=True)
    for j, (q, c) in enumerate(pairs):
        for name, style in ((q, "-"), (c, "--")):
            axes[0, j].plot(z, act.ACTIVATIONS[name](z), style, label=name)
            axes[1, j].plot(z, act.DERIVATIVES[name](z), style, label=name)
        axes[0, j].set(title=f"{q} vs {c}", ylabel="f(z)")
        axes[1, j].set(xlabel="pre-activation z", ylabel="f'(z)")
        axes[0, j].legend()
        axes[1, j].legend()
    fig.suptitle("Activations and their exact derivatives (paper Figs. 3-5)")
    fig.tight_layout()
    return _save(fig, path)


def trajectories(path):
    """Figure 6: desired and actual paths of the four corner robots."""
    plt = _plt()
    mass = np.array([5.0, 5.0, 20.0, 20.0])
    inertia = np.array([0.1, 0.25, 0.1, 0.25])
    res = simulate(mass, inertia)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    ax = axes[0]
    ax.plot(*res.desired_pose[:, :2].T, "k--", lw=2, label="desired")
    for k in range(4):
        label = f"m = {mass[k]:g} kg, Iz = {inertia[k]:g} kg m$^2$"
        ax.plot(*res.pose[k, :, :2].T, lw=1.2, label=label)
        axes[1].plot(res.time, np.hypot(*res.error[k].T), lw=1.2, label=label)
    ax.set(xlabel="X [m]", ylabel="Y [m]", title="Desired and actual paths (Fig. 6)")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    axes[1].set(
        xlabel="t [s]", ylabel="position error [m]", title="Tracking error over the run"
    )
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def _fate(status, j):
    """How a fit ended, for output ``j``: diverged, collapsed, stopped or ran."""
    if status is None:
        return None
    if status["diverged"]:
        return "diverged"
    if status["collapsed"][j]:
        return "collapsed"
    if status["n_iter"] < status["max_iter"]:
        return "stopped"
    return None


#: How each fate is marked at the point where the fit ended.
FATE_MARKERS = {
    "diverged": dict(marker="X", s=90, color="tab:red"),
    "collapsed": dict(marker="o", s=70, facecolors="none", edgecolors="tab:red", lw=2),
    "stopped": dict(marker="|", s=160, color="k"),
}


#: How each network's cost curve is drawn where the two may coincide: CANN
#: wide and pale underneath, QANN dashed with open markers on top.
CURVE_STYLES = {
    "CANN": dict(ls="-", lw=3.4, alpha=0.5, zorder=2),
    "QANN": dict(ls="--", lw=1.4, marker="o", mfc="none", ms=5, zorder=3),
}


def _steps(protocol):
    """What one step of a protocol's solver is called: (axis label, word)."""
    if protocol == "standardised":
        return "L-BFGS iteration", "iteration"
    return "epoch", "epoch"


def cost_curves(details, protocol, path):
    """Figure 7: training RMSE per solver step of both networks, per target.

    A step is an epoch of gradient descent under the paper protocol and an
    L-BFGS iteration under the standardised one. Both networks are drawn
    wherever they ran, so that each shows where the two coincide: CANN wide
    and pale, QANN dashed with open markers on top, the steps on a log
    axis. A fit that diverged, collapsed to a constant or stopped early is
    marked at its last finite step and named in the legend, and a curve
    with no finite point says so in the panel.
    """
    plt = _plt()
    axis_label, word = _steps(protocol)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for network in sorted(details, key=lambda n: n != "CANN"):  # QANN drawn last
        d = details[network]
        curve = np.asarray(d["rmse_curve"], dtype=float).reshape(-1, len(TARGETS))
        steps = np.arange(1, len(curve) + 1)
        for j in range(len(TARGETS)):
            ax = axes[j]
            y = curve[:, j]
            finite = np.isfinite(y) & (y > 0)
            fate = _fate(d.get("status"), j)
            end = int(np.flatnonzero(finite)[-1]) + 1 if finite.any() else 0
            label = network + (f" ({fate} at {word} {end})" if fate and end else "")
            ax.plot(
                steps[finite],
                y[finite],
                color=COLORS[network],
                label=label,
                markevery=0.08,  # evenly spaced on the log axis
                **CURVE_STYLES.get(network, dict(ls="-", lw=1.6)),
            )
            if fate and end:
                ax.scatter(end, y[end - 1], zorder=4, **FATE_MARKERS[fate])
            if not finite.any():
                ax.text(
                    0.02,
                    0.05 if network == "QANN" else 0.12,
                    f"{network}: no finite training RMSE ({fate or f'no {word}s'})",
                    transform=ax.transAxes,
                    color=COLORS[network],
                )
    for j, t in enumerate(TARGETS):
        title = f"{t}: training RMSE per {axis_label} ({protocol})"
        axes[j].set(
            xlabel=axis_label,
            ylabel=f"training RMSE [{UNITS[t]}]",
            title=title + (" (Fig. 7)" if protocol == "paper" else ""),
            xscale="log",
            yscale="log",
        )
        axes[j].legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def predictions(details, protocol, path):
    """Figures 8-10: predicted against actual, training and validation."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 9.5))
    for i, (part, fig_no) in enumerate((("train", "8-9"), ("val", "10"))):
        for j, t in enumerate(TARGETS):
            ax = axes[i, j]
            for network, d in details.items():
                y = np.asarray(d[part])[:, j]
                p = np.asarray(d[f"pred_{part}"])[:, j]
                ax.scatter(y, p, s=10, alpha=0.6, color=COLORS[network], label=network)
            y = np.asarray(next(iter(details.values()))[part])[:, j]
            lims = [y.min(), y.max()]
            ax.plot(lims, lims, "k--", lw=1, label="ideal")
            name = "training" if part == "train" else "validation"
            ax.set(
                xlabel=f"actual {t} [{UNITS[t]}]",
                ylabel=f"predicted {t} [{UNITS[t]}]",
                title=f"{t}, {name} (Fig. {fig_no}), {protocol}",
            )
            ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def residuals(details, protocol, path):
    """Predicted - actual against actual: what the diagonal of Figs. 8-10 hides."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 9.5))
    for i, part in enumerate(("train", "val")):
        for j, t in enumerate(TARGETS):
            ax = axes[i, j]
            for network, d in details.items():
                y = np.asarray(d[part])[:, j]
                r = np.asarray(d[f"pred_{part}"])[:, j] - y
                rmse = float(np.sqrt(np.mean(r**2)))
                ax.scatter(
                    y,
                    r,
                    s=10,
                    alpha=0.6,
                    color=COLORS[network],
                    label=f"{network} (RMSE {rmse:.3g})",
                )
            ax.axhline(0.0, color="k", ls="--", lw=1)
            name = "training" if part == "train" else "validation"
            ax.set(
                xlabel=f"actual {t} [{UNITS[t]}]",
                ylabel=f"predicted - actual [{UNITS[t]}]",
                title=f"{t}, {name} residuals, {protocol}",
            )
            ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def _outcome_rows(trials):
    """The paper protocol's trials on the main randomised split."""
    return trials[trials.split.map(is_main_random) & (trials.protocol == "paper")]


def outcome_trials(trials, available=None):
    """The paper protocol's QANN trials :func:`qann_outcomes` draws.

    Parameters
    ----------
    trials : DataFrame
        ``trials.csv``; its main randomised split's rows are read.
    available : iterable of int, optional
        The trials that may be chosen (those that kept their details);
        all when None.

    Returns
    -------
    learned, failed : int or None
        The lowest trial number whose QANN learned mass (``learned_mass``)
        and the lowest whose QANN did not; None where there is none.
    """
    rows = _outcome_rows(trials)
    rows = rows[rows.network == "QANN"]
    if available is not None:
        rows = rows[rows.trial.isin([int(k) for k in available])]
    if "learned_mass" in rows:
        ok = rows["learned_mass"].astype(bool).to_numpy()
    else:
        ok = learned(rows["val_rmse_mass"], rows["mean_val_rmse_mass"])
    numbers = rows.trial.to_numpy()
    return tuple(int(numbers[pick].min()) if pick.any() else None for pick in (ok, ~ok))


def _validation_r2(rows, network, trial, t):
    """Validation R^2 of one fit against the mean predictor (NaN if absent)."""
    row = rows[(rows.network == network) & (rows.trial == trial)]
    if row.empty:
        return math.nan
    r = row.iloc[0]
    return float(1 - (r[f"val_rmse_{t}"] / r[f"mean_val_rmse_{t}"]) ** 2)


def _r2_text(r2):
    return f"{r2:.2f}" if np.isfinite(r2) else "n/a"


def _outcome_panel(ax, rows, details, trial, j, kind):
    """Predicted against actual of QANN trial ``trial``, target ``j``; the
    CANN of the same trial pale behind it where its details were kept."""
    t = TARGETS[j]
    actual = np.asarray(details["QANN"][trial]["val"])[:, j]
    for network, style in (("CANN", dict(alpha=0.35, s=10)), ("QANN", dict(s=14))):
        d = details.get(network, {}).get(trial)
        if d is None:
            if network == "CANN":
                ax.text(
                    0.02,
                    0.95,
                    f"CANN of trial {trial}: no predictions kept",
                    transform=ax.transAxes,
                    va="top",
                    fontsize=8,
                    color="gray",
                )
            continue
        y, p = np.asarray(d["val"])[:, j], np.asarray(d["pred_val"])[:, j]
        r2 = _r2_text(_validation_r2(rows, network, trial, t))
        ax.scatter(
            y,
            p,
            color=COLORS[network],
            label=f"{network} (validation R$^2$ {r2})",
            **style,
        )
    lims = [float(np.min(actual)), float(np.max(actual))]
    ax.plot(lims, lims, "k--", lw=1, label="ideal")
    r2 = _r2_text(_validation_r2(rows, "QANN", trial, t))
    ax.set(
        xlabel=f"actual {t} [{UNITS[t]}]",
        ylabel=f"predicted {t} [{UNITS[t]}]",
        title=f"QANN trial {trial} ({kind} mass): {t}, validation R$^2$ {r2}",
    )
    ax.legend(fontsize=8, loc="lower right")


def qann_outcomes(trials, details, path):
    """A paper-protocol QANN trial that learned mass beside one that did not.

    Predicted against actual on the validation robots, rows the two trials
    (:func:`outcome_trials`: the lowest trial number of each kind),
    columns the targets, each title with the trial's validation R^2; the
    CANN of the same trial pale, where its details were kept. A kind with
    no trial says so in its panels.

    Parameters
    ----------
    trials : DataFrame
        ``trials.csv``.
    details : dict
        ``{network: {trial: details}}`` of the paper protocol.
    path : str
        The PNG file.
    """
    plt = _plt()
    rows = _outcome_rows(trials)
    chosen = outcome_trials(trials, details.get("QANN", {}))
    fig, axes = plt.subplots(2, 2, figsize=(11, 9.5))
    for i, (kind, trial) in enumerate(zip(("learned", "failed to learn"), chosen)):
        for j, t in enumerate(TARGETS):
            if trial is not None:
                _outcome_panel(axes[i, j], rows, details, trial, j, kind)
                continue
            axes[i, j].text(
                0.5,
                0.5,
                f"no QANN trial of the paper protocol {kind} mass",
                transform=axes[i, j].transAxes,
                ha="center",
                va="center",
            )
            axes[i, j].set(
                title=f"{t}: no trial that {kind} mass", xticks=[], yticks=[]
            )
    fig.suptitle(
        "Paper protocol, validation robots: a QANN trial that learned mass and "
        "one that did not (the same trial's CANN pale)"
    )
    fig.tight_layout()
    return _save(fig, path)


def _learning_means(ax, table_rows, t):
    """Top row: mean validation RMSE per network and protocol, bars the
    sd over the trials."""
    for (protocol, network), sub in table_rows.groupby(["protocol", "network"]):
        g = sub.groupby("n_train")[f"val_rmse_{t}"]
        ax.errorbar(
            g.mean().index,
            g.mean(),
            yerr=g.std().fillna(0.0),
            capsize=3,
            color=COLORS[network],
            ls=":" if protocol == "paper" else "-",
            marker="o",
            label=f"{network}, {protocol}",
        )
    floor = table_rows[f"mean_val_rmse_{t}"].mean()
    ax.axhline(floor, color="tab:red", ls="--", label="mean predictor")
    ax.set(
        ylabel=f"validation RMSE [{UNITS[t]}]",
        title=f"{t}: learning curve (mean; bars: sd over the trials)",
        yscale="log",
    )


#: The difference panels' protocols: colour and a dodge along the size axis.
PROTOCOL_STYLES = {
    "paper": dict(color="tab:blue", ls=":", dodge=0.97),
    "standardised": dict(color="tab:orange", ls="-", dodge=1.03),
}


def _learning_differences(ax, comparisons, t):
    """Bottom row: QANN - CANN per protocol and size, with each
    comparison's own 95 % interval (``ci_low``, ``ci_high``); a size whose
    comparison has under two pairs is left out, as the table leaves it."""
    mine = [
        c for c in comparisons if str(c["target"]).split(" [")[0] == t and c["n"] >= 2
    ]
    for protocol in dict.fromkeys(c["protocol"] for c in mine):
        cs = sorted(
            (c for c in mine if c["protocol"] == protocol), key=lambda c: c["size"]
        )
        style = PROTOCOL_STYLES.get(protocol, dict(color="k", ls="-", dodge=1.0))
        x = np.array([c["size"] for c in cs], dtype=float) * style["dodge"]
        mean = np.array([c["mean_diff"] for c in cs], dtype=float)
        low = np.array([c["ci_low"] for c in cs], dtype=float)
        high = np.array([c["ci_high"] for c in cs], dtype=float)
        ax.plot(
            x,
            mean,
            ls=style["ls"],
            marker="o",
            color=style["color"],
            label=f"{protocol} protocol",
        )
        # The interval exactly as the table prints it, whatever the mean.
        ax.errorbar(
            x,
            (low + high) / 2,
            yerr=(high - low) / 2,
            fmt="none",
            capsize=4,
            color=style["color"],
        )
    ax.axhline(0.0, color="k", lw=1)
    ax.set(
        xlabel="training robots",
        ylabel=f"QANN - CANN validation RMSE [{UNITS[t]}]",
        title=f"{t}: QANN - CANN where both learned\n(mean, 95 % interval of the table)",
    )


def learning_curve(table_rows, comparisons, path):
    """Validation RMSE against training robots, both networks, per target.

    Top row: ``table_rows`` (the learning curve's trials, one row per
    trial, network, protocol and size), the mean per network and its sd
    over the trials; the paper protocol dotted, the standardised solid.
    Bottom row: the paired difference QANN - CANN of ``comparisons``
    (:func:`~sklearn_qann.study._findings.learning_comparisons`: dicts
    with ``protocol``, ``size``, ``target``, ``mean_diff``, ``ci_low``,
    ``ci_high`` and ``n``), each with the interval the learning-curve
    table prints.
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(12, 9), sharex="col")
    sizes = sorted(
        {int(n) for n in table_rows["n_train"].unique()}
        | {int(c["size"]) for c in comparisons}
    )
    for j, t in enumerate(TARGETS):
        _learning_means(axes[0, j], table_rows, t)
        _learning_differences(axes[1, j], comparisons, t)
        for ax in axes[:, j]:
            ax.set_xscale("log")
            ax.set_xticks(sizes, [str(n) for n in sizes])
            ax.tick_params(axis="x", which="minor", bottom=False, labelbottom=False)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


#: The tuned value of each protocol's searches, in words.
PARAM_NAMES = {"learning_rate_init": "learning rate", "alpha": "L2 penalty"}
#: What each protocol's swarm fitness measures, and in which unit.
FITNESS_UNITS = {
    "paper": "hold-out RMSE [target units, mean of kg and kg m$^2$]",
    "standardised": "hold-out RMSE [sd of the targets]",
}
#: Each swarm repeat's line style and marker.
SEED_STYLES = (("-", "o"), ("--", "^"), (":", "s"), ("-.", "D"), ((0, (1, 3)), "v"))


def swarm_panels(searches):
    """The searches :func:`swarm` draws, per protocol (paper first): the
    one-split fitness on all the tuning robots, every swarm repeat."""
    out = {}
    for key, s in searches.items():
        if key.splits == 1 and key.size == 0:
            out.setdefault(key.protocol, []).append((key, s))
    return {p: out[p] for p in sorted(out, key=lambda p: p != "paper")}


def swarm(searches, path):
    """The swarm's convergence and every particle's score, per protocol.

    ``searches`` maps each :class:`~sklearn_qann.study._tasks.SearchKey` to
    its record; those of :func:`swarm_panels` are drawn, one row of panels
    per protocol, so that each axis has one unit: the paper protocol's
    fitness is in the targets' own units (mostly kg), the standardised
    one's in standard deviations of the targets. Each repeat of a swarm
    (``key.seed``) has its line style and marker.
    """
    plt = _plt()
    panels = swarm_panels(searches)
    n_rows = max(len(panels), 1)
    fig, axes = plt.subplots(n_rows, 2, figsize=(12, 4.3 * n_rows), squeeze=False)
    for i, (protocol, items) in enumerate(panels.items()):
        converge, particles = axes[i]
        for key, s in items:
            ls, marker = SEED_STYLES[key.seed % len(SEED_STYLES)]
            label = f"{key.network}, swarm seed {key.seed}"
            best = -np.asarray(s["convergence_curve"], dtype=float)
            converge.plot(
                np.arange(1, len(best) + 1),
                best,
                ls=ls,
                marker=marker,
                color=COLORS[key.network],
                label=label,
            )
            particles.scatter(
                np.asarray(s["values"], dtype=float),
                -np.asarray(s["scores"], dtype=float),
                s=14,
                marker=marker,
                alpha=0.6,
                color=COLORS[key.network],
                label=label,
            )
        param = items[0][1]["param"]
        ylabel = FITNESS_UNITS.get(protocol, "hold-out RMSE")
        converge.set(
            xlabel="swarm step",
            ylabel=ylabel,
            yscale="log",
            title=f"{protocol} protocol: best hold-out RMSE per step",
        )
        converge.xaxis.get_major_locator().set_params(integer=True)
        particles.set(
            xlabel=PARAM_NAMES.get(param, param.replace("_", " ")),
            ylabel=ylabel,
            title=f"{protocol} protocol: every particle evaluated",
            xscale="log",
            yscale="log",
        )
        for ax in (converge, particles):
            ax.legend(fontsize=8)
    if not panels:
        axes[0, 0].text(0.5, 0.5, "no swarm search ran", ha="center")
    fig.tight_layout()
    return _save(fig, path)


def distribution_groups(trials):
    """The boxes of :func:`trial_distributions`, in ``trials.csv`` order.

    Returns
    -------
    rows : DataFrame
        The networks' trials on the randomised splits (every swarm repeat,
        fitness and the Table 3 rates) and on the 50/21 grid splits.
    groups : list of (split, protocol, network)
        One per box: each split, its protocols, the networks that ran.
    """
    rows = trials[
        (trials.split.map(is_randomised) | (trials.split == "50/21"))
        & trials.network.isin(NETWORKS)
    ]
    groups = []
    for split in rows.split.unique():
        sub = rows[rows.split == split]
        for protocol in sub.protocol.unique():
            ran = set(sub[sub.protocol == protocol].network)
            groups += [(split, protocol, n) for n in NETWORKS if n in ran]
    return rows, groups


def _split_words(split):
    """A split's tick label: its parts one a line."""
    return "50/21 grid" if split == "50/21" else split.replace(", ", "\n")


def _box_positions(groups):
    """x of each box: the networks side by side, a gap between protocols
    and a wider one between splits."""
    x, out, last = 0.0, [], None
    for split, protocol, _ in groups:
        if last is not None:
            x += (
                1.0 if (split, protocol) == last else (1.6 if split == last[0] else 2.2)
            )
        out.append(x)
        last = (split, protocol)
    return np.array(out)


def trial_distributions(trials, path):
    """Validation RMSE over the trials: one box per split, protocol and
    network (:func:`distribution_groups`), one panel per target.

    The randomised splits (every swarm repeat and the Table 3 rates) and
    the 50/21 grid splits side by side, the networks coloured; each
    split's mean predictor is drawn over its own boxes, since the floors
    differ between the splits' robots.
    """
    from matplotlib.patches import Patch

    plt = _plt()
    rows, groups = distribution_groups(trials)
    x = _box_positions(groups)
    width = max(10.0, 0.55 * len(groups) + 3)
    fig, axes = plt.subplots(len(TARGETS), 1, figsize=(width, 9.5), squeeze=False)
    clusters = list(dict.fromkeys((s, p) for s, p, _ in groups))
    for j, t in enumerate(TARGETS):
        ax = axes[j, 0]
        data = [
            rows[(rows.split == s) & (rows.protocol == p) & (rows.network == n)][
                f"val_rmse_{t}"
            ]
            .dropna()
            .to_numpy()
            for s, p, n in groups
        ]
        boxes = ax.boxplot(
            data, positions=x, widths=0.75, showmeans=True, patch_artist=True
        )
        for patch, (_, _, network) in zip(boxes["boxes"], groups):
            patch.set(facecolor=COLORS[network], alpha=0.55)
        handles = [Patch(facecolor=COLORS[n], alpha=0.55, label=n) for n in NETWORKS]
        for k, split in enumerate(dict.fromkeys(s for s, _, _ in groups)):
            at = x[[g[0] == split for g in groups]]
            floor = rows.loc[rows.split == split, f"mean_val_rmse_{t}"].mean()
            line = ax.hlines(
                floor,
                at.min() - 0.5,
                at.max() + 0.5,
                colors="tab:red",
                linestyles="--",
                label="mean predictor (per split)",
            )
            if k == 0:
                handles.append(line)
        ticks = [x[[(s, p) == c for s, p, _ in groups]].mean() for c in clusters]
        ax.set_xticks(
            ticks, [f"{_split_words(s)}\n{p}" for s, p in clusters], fontsize=8
        )
        ax.set(
            ylabel=f"validation RMSE [{UNITS[t]}]",
            title=f"{t}: validation RMSE of every trial, per split, protocol and "
            "network (box: quartiles, triangle: mean)",
            yscale="log",
        )
        ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1, 1))
    fig.tight_layout()
    return _save(fig, path)


def noise_sweep(trials, path):
    """Validation RMSE against sensor noise: networks and both least squares."""
    plt = _plt()
    rows = trials[trials["split"] == "noise"]
    levels = sorted(rows["noise_mm"].unique())
    x = np.arange(len(levels))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for j, t in enumerate(TARGETS):
        ax = axes[j]
        for network in (*NETWORKS, *LEAST_SQUARES):
            sub = rows[rows.network == network].groupby("noise_mm")[f"val_rmse_{t}"]
            mean, sd = sub.mean().reindex(levels), sub.std().reindex(levels)
            least = LEAST_SQUARES.get(network)
            ax.errorbar(
                x,
                mean,
                yerr=sd,
                capsize=3,
                color=COLORS[network],
                label=network if least is None else least[1],
                **STYLES.get(network, dict(marker="o")),
            )
        floor = rows[f"mean_val_rmse_{t}"].mean()
        ax.axhline(floor, color="tab:red", ls="--", label="mean predictor")
        ax.set_xticks(x, [f"{v:g}" for v in levels])
        ax.set(
            xlabel="position noise sd [mm]",
            ylabel=f"validation RMSE [{UNITS[t]}]",
            title=f"{t}: sensor-noise sweep",
            yscale="log",
        )
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def robustness(trials, path):
    """Validation RMSE per robustness condition and network, log scale."""
    plt = _plt()
    rows = robustness_rows(trials)
    conditions = [(f, *c) for f in FEATURE_KINDS for c in CONDITIONS]
    x = np.arange(len(conditions))
    width = 0.8 / len(NETWORKS)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5))
    for j, t in enumerate(TARGETS):
        ax = axes[j]
        for k, network in enumerate(NETWORKS):
            sub = rows[rows.network == network].groupby(
                ["features", "training", "test_robots"]
            )[f"val_rmse_{t}"]
            mean = sub.mean().reindex(conditions)
            sd = sub.std().reindex(conditions).fillna(0.0)
            ax.bar(
                x + (k - (len(NETWORKS) - 1) / 2) * width,
                mean,
                width,
                yerr=sd,
                capsize=3,
                color=COLORS[network],
                label=network,
            )
        floor = rows[f"mean_val_rmse_{t}"].mean()
        ax.axhline(floor, color="tab:red", ls="--", label="mean predictor")
        ax.set_xticks(
            x,
            [f"{f}\n{tr}\n-> {te}" for f, tr, te in conditions],
            fontsize=7,
        )
        ax.set(
            xlabel="features, training robots -> test robots",
            ylabel=f"validation RMSE [{UNITS[t]}]",
            title=f"{t}: nominal against randomised training",
            yscale="log",
        )
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def cusp_figure(record, path):
    """QANN's training residuals against the target, three ways (:mod:`._cusp`):
    as the study fits it, with the targets shifted (the kink moves), with a
    linear output (no kink); the kink's target value dashed."""
    plt = _plt()
    rows = record["rows"]
    actual = np.asarray(record["actual"], dtype=float)
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    fig, axes = plt.subplots(
        len(variants), len(TARGETS), figsize=(12, 3.2 * len(variants)), squeeze=False
    )
    for r in rows:
        i, j = variants.index(r["variant"]), TARGETS.index(r["target"])
        ax = axes[i, j]
        ax.scatter(actual[:, j], r["residuals"], s=6, alpha=0.5, color=COLORS["QANN"])
        if np.isfinite(r["kink"]):
            ax.axvline(r["kink"], color="k", ls="--", lw=1, label="output's kink")
            ax.legend(fontsize=8)
        ax.axhline(0.0, color="grey", lw=0.8)
        t = r["target"]
        ax.set(
            xlabel=f"actual {t} [{UNITS[t]}]",
            ylabel=f"predicted - actual [{UNITS[t]}]",
            title=f"{t}: {r['variant']} (RMSE {r['rmse']:.3g})",
        )
    fig.tight_layout()
    return _save(fig, path)


def draw_figures(
    folder, settings, searches, trials, details, comparisons=None, cusp=None
):
    """Every figure of a study, into ``folder``; the ones its parts call for.

    Parameters
    ----------
    folder : str
        Where the PNG files go (created).
    settings : StudySettings
        The learning curve's settings.
    searches : dict of SearchKey to dict
        The searches' records.
    trials : DataFrame
        ``trials.csv``.
    details : dict
        ``{protocol: {network: {trial: details}}}`` of the trials that kept
        them.
    cusp : dict, optional
        The record of :func:`~sklearn_qann.study._cusp.run_cusp`: its
        figure is drawn.
    comparisons : list of dict, optional
        The learning curve's comparisons
        (:func:`~sklearn_qann.study._findings.learning_comparisons`, the
        table's); computed here when None.

    Returns
    -------
    figures : dict of str to str
        Each figure's name and path; the learning curve and robustness
        figures only when those parts ran, ``qann_outcomes`` only when the
        paper protocol's QANN kept details.
    """
    os.makedirs(folder, exist_ok=True)

    def path(name):
        return os.path.join(folder, name)

    figures = {
        "activations": activations(path("activations.png")),
        "trajectories": trajectories(path("trajectories.png")),
    }
    for protocol, by_network in details.items():
        d = {n: fits[0] for n, fits in by_network.items() if 0 in fits}
        figures[f"cost_{protocol}"] = cost_curves(
            d, protocol, path(f"cost_curves_{protocol}.png")
        )
        figures[f"predictions_{protocol}"] = predictions(
            d, protocol, path(f"predictions_{protocol}.png")
        )
        figures[f"residuals_{protocol}"] = residuals(
            d, protocol, path(f"residuals_{protocol}.png")
        )
    if details.get("paper", {}).get("QANN"):
        figures["qann_outcomes"] = qann_outcomes(
            trials, details["paper"], path("qann_outcomes.png")
        )
    if cusp is not None:
        figures["cusp"] = cusp_figure(cusp, path("cusp.png"))
    figures["swarm"] = swarm(searches, path("swarm.png"))
    figures["trials"] = trial_distributions(trials, path("trials.png"))
    figures["noise"] = noise_sweep(trials, path("noise_sweep.png"))
    learning = learning_rows(trials, settings)
    if not learning.empty:
        if comparisons is None:
            comparisons = learning_comparisons(trials, settings)
        figures["learning"] = learning_curve(
            learning, comparisons, path("learning_curve.png")
        )
    if not robustness_rows(trials).empty:
        figures["robustness"] = robustness(trials, path("robustness.png"))
    return figures
