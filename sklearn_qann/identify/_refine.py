r"""Refinement: the simulated closed loop fitted to the logged poses.

The network reads a log through summary features; the log holds more.  The
refinement is the classical closed-loop output-error method of robot
identification (DIDIM / CLOE; Gautier, Janot and Vandanjon, IEEE TCST
2013): simulate the robot's run of the reference under its controller with
trial constants :math:`\theta`, and adjust :math:`\theta` so that the
simulated poses reproduce the logged ones at the logged times.  With the
log's own noise (:mod:`~sklearn_qann.identify._noise`) as weights, the
residuals

.. math::

    r_j(\theta) = \Bigl(\frac{\hat X(t_j) - X_j}{\sigma},\;
    \frac{\hat Y(t_j) - Y_j}{\sigma},\;
    \frac{\operatorname{wrap}(\hat\psi(t_j) - \psi_j)}{\sigma_\psi}\Bigr)

are standard normal at the true constants when the model describes the
robot, and :math:`\min_\theta \sum_j \lVert r_j\rVert^2` is the maximum
likelihood estimate.  Every constant with a range in the config is fitted
(the targets and the nuisances), within its range, on the unit cube
:math:`\theta = (c - low) / (high - low)`, by
:func:`scipy.optimize.least_squares` (trust region reflective, bounds),
started from the network's estimate of the targets and the middle of the
nuisances' ranges.  The Jacobian is central differences of one batch
simulation of :math:`2p + 1` robots (one-sided at a bound).  Simulated poses
on the step grid are interpolated linearly to the log's times (0.01 mm at
1 m/s^2 and a 10 ms step).

Its by-products are the trust a user needs: the covariance
:math:`(J^\top J + 12 I)^{-1}` of the estimate (the Cramer-Rao bound at the
estimate; the 12 is the precision of a uniform prior on the unit range, so
that a constant the log does not inform keeps its range's spread) and the
residuals' :math:`\chi^2` per degree of freedom, the model check: near 1
when the model describes the robot, above it when it does not.
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares
from sklearn.utils import Bunch
from threadpoolctl import threadpool_limits

from ..robot import ClosedLoopRun
from ._noise import estimate_noise

__all__ = ["LogTrack", "closed_loop_run", "reference_start", "refine", "track_log"]

#: Noise below which a log's estimate is not trusted as a weight (m, rad):
#: the model's own interpolation and rounding error.
POSITION_FLOOR = 5e-5
HEADING_FLOOR = 5e-5
#: The prior precision of a constant on its unit range (uniform: 1 / 12).
_PRIOR_PRECISION = 12.0
#: Central-difference step on the unit range.
_STEP = 1e-4
#: A normalised residual given to a trial point whose robot loses the path.
_LOST = 1e3
#: The range of a log's frame correction about the reference's start (rad,
#: m): its first pose's noise, with room.
FRAME_ROTATION = 0.1
FRAME_SHIFT = 0.1


def closed_loop_run(config):
    """The config's reference run, ready to simulate any constants."""
    return ClosedLoopRun(
        path=config.make_path(),
        params=config.params,
        controller=config.controller,
        dt=config.dt,
        n_checkpoints=config.n_checkpoints,
    )


@dataclass(frozen=True)
class LogTrack:
    """A log's samples within the run, its noise and their place on the grid.

    Attributes
    ----------
    t : ndarray of shape (n,)
        Sample times in s within the run.
    pose : ndarray of shape (n, 3)
        Logged ``(x, y, heading)``.
    index, weight : ndarray of shape (n,)
        Grid interval and linear weight of each time.
    noise : float
        Estimated position noise in m (each coordinate).
    heading_noise : float
        Estimated heading noise in rad.
    """

    t: np.ndarray
    pose: np.ndarray
    index: np.ndarray
    weight: np.ndarray
    noise: float
    heading_noise: float

    @property
    def scale(self):
        """The weights' standard deviations, floored (m, m, rad)."""
        position = max(self.noise, POSITION_FLOOR)
        return np.array([position, position, max(self.heading_noise, HEADING_FLOOR)])

    def interpolate(self, poses):
        """``poses`` (n_robots, n_times, 3) on the grid at the log's times."""
        low = poses[:, self.index]
        high = poses[:, self.index + 1]
        w = self.weight[None, :, None]
        return low + w * (high - low)


def track_log(log, run):
    """A :class:`LogTrack` of ``log`` on ``run``'s grid.

    Parameters
    ----------
    log : DataFrame
        ``t, x, y, heading``, as :func:`~sklearn_qann.robot.read_log`
        returns it: ``t = 0`` is the start of the run.
    run : ClosedLoopRun

    Returns
    -------
    track : LogTrack

    Raises
    ------
    ValueError
        For a log with too few samples within the run.
    """
    noise, heading_noise = estimate_noise(log)
    t = np.asarray(log["t"], dtype=float)
    keep = t <= run.duration + 1e-9
    if keep.sum() < 10:
        raise ValueError(
            f"only {int(keep.sum())} samples fall within the run's "
            f"{run.duration:.2f} s; a fit needs at least 10."
        )
    t = np.minimum(t[keep], run.duration)
    pose = np.column_stack(
        [np.asarray(log[c], dtype=float)[keep] for c in ("x", "y", "heading")]
    )
    position = t / run.dt
    index = np.minimum(np.floor(position).astype(int), len(run.time) - 2)
    return LogTrack(t, pose, index, position - index, noise, heading_noise)


class _Problem:
    """The weighted residuals of one robot's constants against its logs.

    With ``frames``, each log also has a small rigid transform about the
    reference's start ``origin`` (rotation, then shift; three more unknowns
    per log), for logs moved into the reference's frame by their first,
    noisy pose (:func:`~sklearn_qann.robot.align_log`).
    """

    def __init__(self, run, names, bounds, tracks, frames=False, origin=(0.0, 0.0)):
        self.run = run
        self.names = tuple(names)
        self.p = len(self.names)
        frame_bounds = [(-FRAME_ROTATION, FRAME_ROTATION)] + 2 * [
            (-FRAME_SHIFT, FRAME_SHIFT)
        ]
        bounds = list(bounds) + (frame_bounds * len(tracks) if frames else [])
        self.low, self.high = (np.array(b, dtype=float) for b in zip(*bounds))
        self.tracks = tracks
        self.frames = frames
        self.origin = np.asarray(origin, dtype=float)

    def values(self, theta):
        """Constants by name for points ``theta`` of shape (n, p)."""
        return {
            name: self.low[i] + theta[:, i] * (self.high[i] - self.low[i])
            for i, name in enumerate(self.names)
        }

    def simulate(self, theta):
        """Grid poses of the points ``theta`` (n, >= p): (n, n_times, 3)."""
        values = self.values(np.atleast_2d(theta))
        n = len(next(iter(values.values())))
        params = self.run.params
        mass = values.pop("mass", np.full(n, params.mass))
        inertia = values.pop("inertia", np.full(n, params.inertia))
        with np.errstate(all="ignore"):
            return self.run.poses(mass, inertia, values or None)

    def logged(self, k, theta):
        """Log ``k``'s poses, moved by the points' transforms: (n, n_times, 3)."""
        pose = self.tracks[k].pose[None]
        if not self.frames:
            return pose
        at = self.p + 3 * k + np.arange(3)
        rotation, dx, dy = (
            (self.low[i] + theta[:, i] * (self.high[i] - self.low[i]))[:, None]
            for i in at
        )
        x, y = pose[..., 0] - self.origin[0], pose[..., 1] - self.origin[1]
        c, s = np.cos(rotation), np.sin(rotation)
        return np.stack(
            [
                self.origin[0] + c * x - s * y + dx,
                self.origin[1] + s * x + c * y + dy,
                pose[..., 2] + rotation,
            ],
            axis=-1,
        )

    def residuals_of(self, poses, theta):
        """Weighted residuals (n_points, n_residuals) of grid poses."""
        parts = []
        for k, track in enumerate(self.tracks):
            with np.errstate(all="ignore"):
                diff = track.interpolate(poses) - self.logged(k, theta)
                diff[..., 2] = np.remainder(diff[..., 2] + np.pi, 2 * np.pi) - np.pi
                parts.append((diff / track.scale).reshape(len(poses), -1))
        r = np.concatenate(parts, axis=1)
        return np.where(np.isfinite(r), r, _LOST)

    def fun(self, theta):
        theta = theta[None]
        return self.residuals_of(self.simulate(theta), theta)[0]

    def jac(self, theta):
        m = len(theta)
        up = np.minimum(theta + _STEP, 1.0)
        down = np.maximum(theta - _STEP, 0.0)
        points = np.repeat(theta[None], 2 * m, axis=0)
        points[np.arange(m), np.arange(m)] = up
        points[m + np.arange(m), np.arange(m)] = down
        # The constants' points need simulations; a frame's only the centre's.
        p = self.p
        if m == p:
            poses = self.simulate(points)
        else:
            sim = self.simulate(
                np.concatenate([points[:p, :p], points[m : m + p, :p], theta[None, :p]])
            )
            centre = np.repeat(sim[-1:], m - p, axis=0)
            poses = np.concatenate([sim[:p], centre, sim[p : 2 * p], centre])
        r = self.residuals_of(poses, points)
        return ((r[:m] - r[m:]) / (up - down)[:, None]).T


def refine(
    run, logs, names, bounds, start, *, max_nfev=60, frames=False, origin=(0.0, 0.0)
):
    """Fit constants to logged runs of one robot (closed-loop output error).

    Parameters
    ----------
    run : ClosedLoopRun
        The reference run (:func:`closed_loop_run` of the config).
    logs : list of LogTrack
        One robot's logs (:func:`track_log`): the constants are shared.
    names : sequence of str
        The fitted constants (:class:`~sklearn_qann.robot.RobotParams`
        fields).
    bounds : sequence of (float, float)
        Each constant's range.
    start : sequence of float
        Starting values (clipped into the ranges).
    max_nfev : int, default=60
        Function evaluations at most.
    frames : bool, default=False
        Also fit each log's small rigid transform about ``origin`` (logs
        aligned by their first pose): rotation within
        ``FRAME_ROTATION`` rad, shift within ``FRAME_SHIFT`` m.
    origin : (float, float), default=(0.0, 0.0)
        The reference's start position, the centre of those rotations.

    Returns
    -------
    fit : Bunch
        ``constants`` (dict of the fitted constants), ``covariance`` (p, p, in
        the constants' units, :math:`(J^\\top J + 12 I)^{-1}` scaled),
        ``chi2_dof`` (weighted residual sum of squares per degree of
        freedom), ``residual`` (RMS position residual per log, m),
        ``fitted`` (the fitted poses at each log's times), ``theta`` (the
        unit-range point), ``jacobian`` (of the weighted residuals on the
        unit range), ``nfev``, ``n_residuals``, ``tracks`` (the logs, moved
        by their fitted transforms) and ``frames`` (per log ``(rotation,
        dx, dy)``, zeros without ``frames``).
    """
    problem = _Problem(run, names, bounds, logs, frames=frames, origin=origin)
    width = problem.high - problem.low
    start = np.concatenate(
        [
            np.asarray(start, dtype=float),
            0.5 * (problem.low + problem.high)[problem.p :],
        ]
    )
    theta0 = np.clip((start - problem.low) / width, 0, 1)
    # One BLAS thread: the trust region's small SVDs run 15x faster so.
    with threadpool_limits(1):
        result = least_squares(
            problem.fun,
            theta0,
            jac=problem.jac,
            bounds=(0.0, 1.0),
            method="trf",
            x_scale="jac",
            max_nfev=max_nfev,
        )
        return _summary(problem, result.x, result.jac, result.fun, result.nfev)


def _summary(problem, theta, jac, r, nfev):
    m, p = len(theta), problem.p
    information = jac.T @ jac + _PRIOR_PRECISION * np.eye(m)
    width = problem.high - problem.low
    covariance = (np.linalg.inv(information) * np.outer(width, width))[:p, :p]
    poses = problem.simulate(theta)
    fitted, residual, tracks, frames = [], [], [], []
    for k, track in enumerate(problem.tracks):
        at = track.interpolate(poses)[0]
        track = replace(track, pose=problem.logged(k, theta[None])[0])
        fitted.append(at)
        tracks.append(track)
        with np.errstate(all="ignore"):
            d = at[:, :2] - track.pose[:, :2]
            residual.append(float(np.sqrt(np.mean(d * d))))
        at = p + 3 * k + np.arange(3)
        frames.append(
            tuple(float(v) for v in problem.low[at] + theta[at] * width[at])
            if problem.frames
            else (0.0, 0.0, 0.0)
        )
    n = r.size
    return Bunch(
        constants={k: float(v[0]) for k, v in problem.values(theta[None]).items()},
        covariance=covariance,
        chi2_dof=float(r @ r / max(n - m, 1)),
        residual=residual,
        fitted=fitted,
        theta=theta,
        jacobian=jac,
        nfev=int(nfev),
        n_residuals=int(n),
        tracks=tracks,
        frames=frames,
    )


def fit_logs(config, logs, start, *, joint=False, run=None, frames=False):
    """Refine the config's constants on logs (each alone, or jointly).

    Parameters
    ----------
    config : RobotConfig
        Every constant of ``config.ranges`` is fitted within its range.
    logs : list of DataFrame
        Logged runs (``t, x, y, heading``).
    start : ndarray of shape (n_logs, n_targets) or (n_targets,)
        Starting values of the targets (the network's estimates); the
        nuisances start in the middle of their ranges.
    joint : bool, default=False
        One robot: one fit of all the logs, ``start`` of shape
        ``(n_targets,)``.
    run : ClosedLoopRun or None, default=None
        The config's run, if already built.
    frames : bool, default=False
        Also fit each log's frame correction (:func:`refine`): for logs
        moved onto the reference's start by their first pose.

    Returns
    -------
    fits : list of Bunch
        One per log (one in all with ``joint=True``): :func:`refine`'s.
    """
    run = closed_loop_run(config) if run is None else run
    names = [name for name, _ in config.ranges]
    bounds = [b for _, b in config.ranges]
    middle = {name: 0.5 * (low + high) for name, (low, high) in config.ranges}
    tracks = [track_log(log, run) for log in logs]
    groups = [tracks] if joint else [[t] for t in tracks]
    starts = np.atleast_2d(np.asarray(start, dtype=float))
    origin = reference_start(config)[:2]
    fits = []
    for group, targets in zip(groups, starts):
        values = {**middle, **dict(zip(config.targets, targets))}
        start = [values[n] for n in names]
        fits.append(
            refine(run, group, names, bounds, start, frames=frames, origin=origin)
        )
    return fits


def reference_start(config):
    """The reference's start pose ``(x, y, heading)`` (m, m, rad)."""
    start = config.make_path().evaluate(np.zeros(1))
    return tuple(float(start[k][0]) for k in ("X", "Y", "psi"))


def fit_summaries(config, logs, start, n_jobs=None, progress=None):
    """Each log refined alone, in parallel: the numbers calibration needs.

    Parameters
    ----------
    config : RobotConfig
    logs : list of DataFrame
    start : ndarray of shape (n_logs, n_targets)
    n_jobs : int or None, default=None
        joblib workers (chunks of logs).
    progress : callable or None, default=None
        Called with the number of logs done after each chunk.

    Returns
    -------
    estimate, sd : ndarray of shape (n_logs, n_targets)
        The targets' estimates and standard deviations (the covariance's).
    chi2_dof : ndarray of shape (n_logs,)
    """
    from joblib import Parallel, delayed, effective_n_jobs

    n = len(logs)
    chunks = max(1, min(n, 4 * effective_n_jobs(n_jobs)))
    bounds = np.linspace(0, n, chunks + 1).astype(int)
    pairs = [(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
    parts = []
    for part in Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(_summaries)(config, logs[a:b], start[a:b]) for a, b in pairs
    ):
        parts.append(part)
        if progress is not None:
            progress(len(part[2]))
    return tuple(np.concatenate(arrays) for arrays in zip(*parts))


def _summaries(config, logs, start):
    fits = fit_logs(config, logs, start)
    index = [[name for name, _ in config.ranges].index(t) for t in config.targets]
    estimate = np.array([[f.constants[t] for t in config.targets] for f in fits])
    sd = np.array([np.sqrt(np.diag(f.covariance)[index]) for f in fits])
    chi2 = np.array([f.chi2_dof for f in fits])
    return estimate.reshape(-1, len(index)), sd.reshape(-1, len(index)), chi2


def cramer_rao(config, log, values, *, noise=None, heading_noise=None):
    """The Cramer-Rao bound of the config's constants for one log's times.

    The covariance :math:`(J^\\top J)^{-1}` of any unbiased estimator that
    reads the logged poses, from the Jacobian of the weighted residuals at
    the true constants (the refinement's own Jacobian, without its prior).

    Parameters
    ----------
    config : RobotConfig
        The constants of ``config.ranges`` are the unknowns.
    log : DataFrame
        Gives the sample times (and, unless given, the noise).
    values : dict of str to float
        The true constants.
    noise, heading_noise : float or None, default=None
        The noise in m and rad; ``None`` estimates it from the log.

    Returns
    -------
    covariance : ndarray of shape (p, p)
        In the constants' units, in ``config.ranges``' order.

    Examples
    --------
    >>> from sklearn_qann.identify import RobotConfig
    >>> from sklearn_qann.identify._config import NOMINAL_RANGES
    >>> from sklearn_qann.identify._refine import cramer_rao
    >>> from sklearn_qann.robot import log_from_simulation, simulate
    >>> config = RobotConfig(ranges=NOMINAL_RANGES)
    >>> log = log_from_simulation(simulate([10.0], [0.2]), 0, sample_rate=50.0)
    >>> cov = cramer_rao(config, log, {"mass": 10.0, "inertia": 0.2},
    ...                  noise=0.001, heading_noise=0.0035)
    >>> cov.shape
    (2, 2)
    """
    run = closed_loop_run(config)
    track = track_log(log, run)
    if noise is not None:
        track = replace(track, noise=float(noise))
    if heading_noise is not None:
        track = replace(track, heading_noise=float(heading_noise))
    names = [name for name, _ in config.ranges]
    problem = _Problem(run, names, [b for _, b in config.ranges], [track])
    theta = (np.array([values[n] for n in names]) - problem.low) / (
        problem.high - problem.low
    )
    with threadpool_limits(1):
        jac = problem.jac(np.clip(theta, 0.0, 1.0))
    width = problem.high - problem.low
    return np.linalg.inv(jac.T @ jac) * np.outer(width, width)
