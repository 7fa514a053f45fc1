"""The study's figures: the paper's Figures 3-10 and ours, as PNG files.

Each function draws one figure from the study's results and saves it; none
fits anything; :func:`draw_figures` draws every one of a study. matplotlib
is imported lazily with the non-interactive Agg backend, so a study runs on
a machine without a display.
"""

from __future__ import annotations

import os

import numpy as np

from ..networks import activations as act
from ..robot import FEATURE_KINDS, simulate
from ._findings import learning_rows
from ._robustness import CONDITIONS
from ._settings import NETWORKS, TARGETS, UNITS
from ._tables import robustness_rows
from ._tasks import one_split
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


def cost_curves(details, protocol, path):
    """Figure 7: training RMSE per epoch of both networks, per target.

    Both networks are drawn wherever they ran (QANN dashed, on top); a fit
    that diverged, collapsed to a constant or stopped early is marked at its
    last finite epoch and named in the legend, and a curve with no finite
    point says so in the panel.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for network in sorted(details, key=lambda n: n != "CANN"):  # QANN drawn last
        d = details[network]
        curve = np.asarray(d["rmse_curve"], dtype=float).reshape(-1, len(TARGETS))
        epochs = np.arange(1, len(curve) + 1)
        for j in range(len(TARGETS)):
            ax = axes[j]
            y = curve[:, j]
            finite = np.isfinite(y) & (y > 0)
            fate = _fate(d.get("status"), j)
            end = int(np.flatnonzero(finite)[-1]) + 1 if finite.any() else 0
            label = network + (f" ({fate} at epoch {end})" if fate and end else "")
            ls = "--" if network == "QANN" else "-"
            ax.plot(
                epochs[finite],
                y[finite],
                ls,
                color=COLORS[network],
                label=label,
                lw=1.6,
                zorder=3 if network == "QANN" else 2,
            )
            if fate and end:
                ax.scatter(end, y[end - 1], zorder=4, **FATE_MARKERS[fate])
            if not finite.any():
                ax.text(
                    0.02,
                    0.05 if network == "QANN" else 0.12,
                    f"{network}: no finite training RMSE ({fate or 'no epochs'})",
                    transform=ax.transAxes,
                    color=COLORS[network],
                )
    for j, t in enumerate(TARGETS):
        axes[j].set(
            xlabel="L-BFGS iteration" if protocol == "standardised" else "epoch",
            ylabel=f"training RMSE [{UNITS[t]}]",
            title=f"{t}: cost per epoch, {protocol} protocol (Fig. 7)",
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


def learning_curve(table_rows, path):
    """Validation RMSE against training robots, both networks, per target.

    ``table_rows`` are the learning curve's trials (one row per trial,
    network, protocol and size): mean and its 95 % t interval per size;
    the paper protocol dotted, the standardised solid.
    """
    from scipy import stats

    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for j, t in enumerate(TARGETS):
        ax = axes[j]
        for (protocol, network), sub in table_rows.groupby(["protocol", "network"]):
            g = sub.groupby("n_train")[f"val_rmse_{t}"]
            mean, sd, n = g.mean(), g.std(), g.count()
            half = stats.t.ppf(0.975, np.maximum(n - 1, 1)) * sd / np.sqrt(n)
            ax.errorbar(
                mean.index,
                mean,
                yerr=half.fillna(0.0),
                capsize=3,
                color=COLORS[network],
                ls=":" if protocol == "paper" else "-",
                marker="o",
                label=f"{network}, {protocol}",
            )
        floor = table_rows[f"mean_val_rmse_{t}"].mean()
        ax.axhline(floor, color="tab:red", ls="--", label="mean predictor")
        sizes = sorted(table_rows["n_train"].unique())
        ax.set_xscale("log")
        ax.set_xticks(sizes, [str(int(n)) for n in sizes])
        ax.tick_params(axis="x", which="minor", bottom=False, labelbottom=False)
        ax.set(
            xlabel="training robots",
            ylabel=f"validation RMSE [{UNITS[t]}]",
            title=f"{t}: learning curve (mean, 95 % interval)",
            yscale="log",
        )
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def swarm(searches, path):
    """The swarm's convergence and every particle's score, per search.

    ``searches`` maps each :class:`~sklearn_qann.study._tasks.SearchKey` to
    its record; those at the paper's one-split fitness are drawn.
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for key, s in one_split(searches).items():
        protocol, network = key.protocol, key.network
        style = "-" if protocol == "paper" else ":"
        best = -np.asarray(s["convergence_curve"])
        axes[0].plot(
            np.arange(1, len(best) + 1),
            best,
            style,
            marker="o",
            color=COLORS[network],
            label=f"{network}, {protocol}",
        )
        values, scores = np.asarray(s["values"]), -np.asarray(s["scores"])
        marker = "o" if protocol == "paper" else "^"
        axes[1].scatter(
            values,
            scores,
            s=14,
            marker=marker,
            alpha=0.6,
            color=COLORS[network],
            label=f"{network}, {protocol} ({s['param']})",
        )
    axes[0].set(
        xlabel="swarm step",
        ylabel="best hold-out RMSE (per protocol's target units)",
        title="Swarm convergence",
        yscale="log",
    )
    axes[0].xaxis.get_major_locator().set_params(integer=True)
    axes[1].set(
        xlabel="tuned value (learning rate, or alpha for L-BFGS)",
        ylabel="hold-out RMSE",
        title="Every particle evaluated",
        xscale="log",
        yscale="log",
    )
    for ax in axes:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def trial_distributions(trials, path):
    """Validation RMSE over the trials, per protocol, network and target."""
    plt = _plt()
    rows = trials[trials["split"].str.endswith("random")]
    groups = [(p, n) for p in rows["protocol"].unique() for n in NETWORKS]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for j, t in enumerate(TARGETS):
        ax = axes[j]
        data = [
            rows[(rows.protocol == p) & (rows.network == n)][f"val_rmse_{t}"].dropna()
            for p, n in groups
        ]
        ax.boxplot(data, showmeans=True)
        ax.set_xticks(range(1, len(groups) + 1), [f"{n}\n{p}" for p, n in groups])
        floor = rows[f"mean_val_rmse_{t}"].mean()
        ax.axhline(floor, color="tab:red", ls="--", label="mean predictor")
        ax.set(
            ylabel=f"validation RMSE [{UNITS[t]}]",
            title=f"{t}: {rows.trial.nunique()} trials, randomised splits",
            yscale="log",
        )
        ax.legend(fontsize=8)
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


def draw_figures(folder, settings, searches, trials, details):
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
        ``{protocol: {network: details}}`` of the trials that kept them.

    Returns
    -------
    figures : dict of str to str
        Each figure's name and path; the learning curve and robustness
        figures only when those parts ran.
    """
    os.makedirs(folder, exist_ok=True)

    def path(name):
        return os.path.join(folder, name)

    figures = {
        "activations": activations(path("activations.png")),
        "trajectories": trajectories(path("trajectories.png")),
    }
    for protocol, d in details.items():
        figures[f"cost_{protocol}"] = cost_curves(
            d, protocol, path(f"cost_curves_{protocol}.png")
        )
        figures[f"predictions_{protocol}"] = predictions(
            d, protocol, path(f"predictions_{protocol}.png")
        )
        figures[f"residuals_{protocol}"] = residuals(
            d, protocol, path(f"residuals_{protocol}.png")
        )
    figures["swarm"] = swarm(searches, path("swarm.png"))
    figures["trials"] = trial_distributions(trials, path("trials.png"))
    figures["noise"] = noise_sweep(trials, path("noise_sweep.png"))
    learning = learning_rows(trials, settings)
    if not learning.empty:
        figures["learning"] = learning_curve(learning, path("learning_curve.png"))
    if not robustness_rows(trials).empty:
        figures["robustness"] = robustness(trials, path("robustness.png"))
    return figures
