"""One picture per log: where the fitted model and the robot part."""

import numpy as np

__all__ = ["plot_fit"]


def plot_fit(log, result, file, *, title=None):
    """Draw a log's fit: the paths, and the residual against the log's noise.

    Parameters
    ----------
    log : DataFrame
        The logged run (its ``attrs["source"]`` is the default title).
    result : Bunch
        One log's result of :meth:`RobotIdentifier.identify` (refined): its
        poses are drawn as the fit saw them, in the reference's frame (moved,
        for an aligned log).
    file : str or path-like
        The PNG to write.
    title : str or None, default=None
        ``None``: the log's file, if it came from one.

    Returns
    -------
    file : str or path-like
        ``file``.

    Examples
    --------
    >>> import os, tempfile
    >>> from sklearn_qann.identify import RobotIdentifier, plot_fit
    >>> from sklearn_qann.robot import log_from_simulation, simulate
    >>> identifier = RobotIdentifier(n_robots=200, n_calibration=50,
    ...                              n_validation=0, n_refined=20, max_runs=1,
    ...                              max_iter=200, random_state=0).fit()
    >>> run = simulate([10.0], [0.2], noise_std=0.001, random_state=0)
    >>> log = log_from_simulation(run, 0, sample_rate=50.0)
    >>> result = identifier.identify(log)[0]
    >>> file = os.path.join(tempfile.mkdtemp(), "run.png")
    >>> os.path.exists(plot_fit(log, result, file))
    True
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fit = result.fits
    track, fitted = fit.tracks[0], fit.fitted[0]
    residual = 1000 * np.hypot(*(fitted[:, :2] - track.pose[:, :2]).T)
    noise = 1000 * max(track.noise, 0.0)
    fig, (ax_path, ax_res) = plt.subplots(
        1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1, 1.4]}
    )
    # The track's poses: the log within the run, in the reference's frame.
    ax_path.plot(
        track.pose[:, 0], track.pose[:, 1], ".", ms=2, color="0.5", label="logged"
    )
    ax_path.plot(fitted[:, 0], fitted[:, 1], "-", lw=1.2, color="C0", label="fitted")
    ax_path.set_aspect("equal", adjustable="datalim")
    ax_path.set_xlabel("x (m)")
    ax_path.set_ylabel("y (m)")
    ax_path.legend(loc="best", fontsize=8)
    ax_path.set_title("path")
    # The distance of a 2-D Gaussian sample: its 95 % quantile is 2.45 sigma.
    ax_res.fill_between(
        track.t, 0, 2.45 * noise, color="C2", alpha=0.2, label="95 % of noise alone"
    )
    ax_res.plot(track.t, residual, lw=0.8, color="C3", label="|logged - fitted|")
    ax_res.set_xlabel("t (s)")
    ax_res.set_ylabel("position residual (mm)")
    ax_res.set_ylim(bottom=0)
    ax_res.legend(loc="upper left", fontsize=8)
    ax_res.set_title(
        f"fit {result.fit}: residual {result.residual_mm:.2f} mm RMS per coordinate, "
        f"noise {result.noise_mm:.2f} mm"
    )
    title = log.attrs.get("source") if title is None else title
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(file, dpi=110)
    plt.close(fig)
    return file
