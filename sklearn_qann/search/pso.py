"""Global-best particle swarm optimisation in a box.

A small, pure optimiser in the style of :mod:`scipy.optimize`:
:func:`minimize` runs a seeded swarm to the end, and :class:`Swarm` is the same
swarm as an ask/tell state object that can be stepped one iteration at a time,
saved with :meth:`Swarm.get_state` and restored with :meth:`Swarm.from_state`
(this is what :class:`~sklearn_qann.PSOSearchCV` uses).

The update of particle ``i`` in dimension ``d`` is (Kennedy & Eberhart 1995,
Shi & Eberhart 1998, constriction constants of Clerc & Kennedy 2002)::

    v <- w * v + c1 * r1 * (p_best - x) + c2 * r2 * (g_best - x)
    v <- clip(v, -max_velocity * range, max_velocity * range)
    x <- x + v            (then reflected or clipped into the box)

with ``r1, r2 ~ U(0, 1)`` drawn afresh per particle, dimension and step.
"""

import numbers

import numpy as np
from scipy.optimize import Bounds, OptimizeResult

__all__ = ["Swarm", "minimize", "PSO_DEFAULTS"]

#: Default constants: the constriction values (w = 0.7298, c1 = c2 = 1.49618)
#: and the paper's initial velocity scale of 0.5 of each range.
PSO_DEFAULTS = {
    "w": 0.7298,
    "c1": 1.49618,
    "c2": 1.49618,
    "velocity_scale": 0.5,
    "max_velocity": 1.0,
    "boundary": "reflect",
}


def _check_bounds(bounds):
    """Return (lower, upper) float arrays from a Bounds or an (n_dims, 2) array."""
    if isinstance(bounds, Bounds):
        lower, upper = np.atleast_1d(bounds.lb), np.atleast_1d(bounds.ub)
        lower, upper = np.broadcast_arrays(lower, upper)
    else:
        try:
            arr = np.asarray(bounds, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"bounds must be a sequence of (low, high) pairs; got {bounds!r}."
            ) from exc
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
            raise ValueError(
                "bounds must be a non-empty sequence of (low, high) pairs, i.e. "
                f"an array of shape (n_dims, 2); got shape {arr.shape}."
            )
        lower, upper = arr[:, 0], arr[:, 1]
    lower = np.asarray(lower, dtype=float).copy()
    upper = np.asarray(upper, dtype=float).copy()
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError(
            f"bounds must be finite; got lower={lower.tolist()}, "
            f"upper={upper.tolist()}."
        )
    bad = np.flatnonzero(~(lower < upper))
    if bad.size:
        d = int(bad[0])
        raise ValueError(
            f"bounds of dimension {d} are empty or reversed: low={float(lower[d])!r} "
            f"must be < high={float(upper[d])!r}."
        )
    return lower, upper


def _check_real(name, value, *, low=0.0, low_open=False, allow_none=False):
    if value is None and allow_none:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not np.isfinite(value)
        or (value <= low if low_open else value < low)
    ):
        op = ">" if low_open else ">="
        raise ValueError(f"{name} must be a finite real {op} {low}; got {value!r}.")
    return float(value)


def _check_int(name, value, *, low=1, allow_none=False):
    if value is None and allow_none:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Integral)
        or value < low
    ):
        raise ValueError(f"{name} must be an integer >= {low}; got {value!r}.")
    return int(value)


def _as_generator(random_state):
    """A numpy Generator from None, an int, a SeedSequence or a Generator."""
    if isinstance(random_state, np.random.RandomState):
        # Legacy RandomState: draw a seed from it, as sklearn would consume it.
        return np.random.default_rng(random_state.randint(np.iinfo(np.int32).max))
    try:
        return np.random.default_rng(random_state)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            "random_state must be None, a non-negative int, a SeedSequence or a "
            f"numpy Generator; got {random_state!r}."
        ) from exc


def _stalled(best_history, patience, tol):
    """True if the best cost improved by at most tol over the last patience steps."""
    if patience is None or len(best_history) <= patience:
        return False
    old, new = best_history[-patience - 1], best_history[-1]
    if not np.isfinite(old):
        # inf -> finite is an improvement; inf -> inf is not (and inf - inf is nan).
        return not np.isfinite(new)
    return bool(old - new <= tol)


class Swarm:
    """Global-best particle swarm as an ask/tell state object.

    The particles start uniformly in the box with velocities uniform in
    ``[-velocity_scale, velocity_scale] * (high - low)``. :meth:`ask` returns
    the positions to evaluate; :meth:`tell` takes their costs, updates the
    personal and global bests and moves the swarm. Costs are minimised; NaN
    costs count as ``+inf`` (the worst).

    Parameters
    ----------
    bounds : sequence of (low, high) pairs or scipy.optimize.Bounds
        Finite box with ``low < high`` in every dimension.
    n_particles : int, default=50
        Number of particles.
    w : float, default=0.7298
        Inertia weight.
    c1 : float, default=1.49618
        Cognitive constant (pull towards each particle's own best).
    c2 : float, default=1.49618
        Social constant (pull towards the swarm's best).
    velocity_scale : float, default=0.5
        Initial velocities are uniform in ``±velocity_scale`` times each range.
    max_velocity : float or None, default=1.0
        Velocities are clamped to ``±max_velocity`` times each range; None
        disables clamping.
    boundary : {"reflect", "clip"}, default="reflect"
        "reflect" mirrors a particle that leaves the box back inside and
        reverses that velocity component; "clip" puts it on the bound and sets
        that velocity component to zero.
    random_state : None, int, SeedSequence or numpy.random.Generator
        Seed of the swarm's :class:`numpy.random.Generator`.

    Attributes
    ----------
    positions : ndarray of shape (n_particles, n_dims)
        Positions to be evaluated next.
    velocities : ndarray of shape (n_particles, n_dims)
        Velocities that moved the particles to ``positions``.
    best_position, best_cost : ndarray, float
        Global best so far (``best_cost`` is inf before the first tell).
    n_steps : int
        Number of :meth:`tell` calls so far.
    history : dict of lists
        Per step: "positions", "velocities", "costs" and "best_cost".

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.pso import Swarm
    >>> swarm = Swarm([(-5, 5), (-5, 5)], n_particles=20, random_state=0)
    >>> for _ in range(50):
    ...     x = swarm.ask()
    ...     _ = swarm.tell(np.sum(x**2, axis=1))
    >>> bool(swarm.best_cost < 1e-6)
    True
    >>> state = swarm.get_state()  # a plain dict: pickle it to checkpoint
    >>> clone = Swarm.from_state(state)
    >>> bool(np.array_equal(clone.ask(), swarm.ask()))
    True
    """

    def __init__(
        self,
        bounds,
        *,
        n_particles=50,
        w=PSO_DEFAULTS["w"],
        c1=PSO_DEFAULTS["c1"],
        c2=PSO_DEFAULTS["c2"],
        velocity_scale=PSO_DEFAULTS["velocity_scale"],
        max_velocity=PSO_DEFAULTS["max_velocity"],
        boundary=PSO_DEFAULTS["boundary"],
        random_state=None,
    ):
        self.lower, self.upper = _check_bounds(bounds)
        self.n_particles = _check_int("n_particles", n_particles)
        self.w = _check_real("w", w)
        self.c1 = _check_real("c1", c1)
        self.c2 = _check_real("c2", c2)
        self.velocity_scale = _check_real("velocity_scale", velocity_scale)
        self.max_velocity = _check_real(
            "max_velocity", max_velocity, low_open=True, allow_none=True
        )
        if boundary not in ("reflect", "clip"):
            raise ValueError(f"boundary must be 'reflect' or 'clip'; got {boundary!r}.")
        self.boundary = boundary
        self.rng = _as_generator(random_state)

        shape = (self.n_particles, self.lower.size)
        span = self.upper - self.lower
        self.positions = self.lower + self.rng.random(shape) * span
        self.velocities = (2.0 * self.rng.random(shape) - 1.0) * (
            self.velocity_scale * span
        )
        self.pbest_positions = self.positions.copy()
        self.pbest_costs = np.full(self.n_particles, np.inf)
        self.best_position = self.positions[0].copy()
        self.best_cost = np.inf
        self.n_steps = 0
        self.history = {"positions": [], "velocities": [], "costs": [], "best_cost": []}

    @property
    def n_dims(self):
        return self.lower.size

    def ask(self):
        """Positions to evaluate next, shape (n_particles, n_dims) (a copy)."""
        return self.positions.copy()

    def tell(self, costs):
        """Record the costs of :meth:`ask`'s positions and move the swarm.

        Parameters
        ----------
        costs : array-like of shape (n_particles,)
            One cost per particle, lower is better; NaN means worst.

        Returns
        -------
        self : Swarm
        """
        costs = np.asarray(costs, dtype=float).reshape(-1)
        if costs.shape != (self.n_particles,):
            raise ValueError(
                f"costs must have shape ({self.n_particles},), one per particle; "
                f"got {costs.shape}."
            )
        costs = np.where(np.isnan(costs), np.inf, costs)
        self.history["positions"].append(self.positions.copy())
        self.history["velocities"].append(self.velocities.copy())
        self.history["costs"].append(costs.copy())

        improved = costs < self.pbest_costs
        self.pbest_positions[improved] = self.positions[improved]
        self.pbest_costs[improved] = costs[improved]
        i = int(np.argmin(self.pbest_costs))
        if self.pbest_costs[i] < self.best_cost:
            self.best_cost = float(self.pbest_costs[i])
            self.best_position = self.pbest_positions[i].copy()
        self.history["best_cost"].append(self.best_cost)
        self.n_steps += 1
        self._move()
        return self

    def _move(self):
        shape = self.positions.shape
        span = self.upper - self.lower
        r1 = self.rng.random(shape)
        r2 = self.rng.random(shape)
        v = (
            self.w * self.velocities
            + self.c1 * r1 * (self.pbest_positions - self.positions)
            + self.c2 * r2 * (self.best_position - self.positions)
        )
        if self.max_velocity is not None:
            vmax = self.max_velocity * span
            v = np.clip(v, -vmax, vmax)
        x = self.positions + v
        outside = (x < self.lower) | (x > self.upper)
        if self.boundary == "clip":
            x = np.clip(x, self.lower, self.upper)
            v = np.where(outside, 0.0, v)
        else:
            # Fold into [low, high] with period 2 * span: handles any overshoot.
            y = np.mod(x - self.lower, 2.0 * span)
            mirrored = y > span
            y = np.where(mirrored, 2.0 * span - y, y)
            x = np.clip(self.lower + y, self.lower, self.upper)
            v = np.where(outside, -v, v)
        self.positions = x
        self.velocities = v

    def get_state(self):
        """The full state as a dict of plain values and arrays (picklable)."""
        return {
            "bounds": np.column_stack([self.lower, self.upper]),
            "n_particles": self.n_particles,
            "w": self.w,
            "c1": self.c1,
            "c2": self.c2,
            "velocity_scale": self.velocity_scale,
            "max_velocity": self.max_velocity,
            "boundary": self.boundary,
            "rng_state": self.rng.bit_generator.state,
            "rng_class": type(self.rng.bit_generator).__name__,
            "positions": self.positions.copy(),
            "velocities": self.velocities.copy(),
            "pbest_positions": self.pbest_positions.copy(),
            "pbest_costs": self.pbest_costs.copy(),
            "best_position": self.best_position.copy(),
            "best_cost": self.best_cost,
            "n_steps": self.n_steps,
            "history": {k: [np.copy(a) for a in v] for k, v in self.history.items()},
        }

    @classmethod
    def from_state(cls, state):
        """Rebuild a swarm from :meth:`get_state`; it continues bit for bit."""
        swarm = cls(
            state["bounds"],
            n_particles=state["n_particles"],
            w=state["w"],
            c1=state["c1"],
            c2=state["c2"],
            velocity_scale=state["velocity_scale"],
            max_velocity=state["max_velocity"],
            boundary=state["boundary"],
        )
        bit_generator = getattr(np.random, state["rng_class"])()
        bit_generator.state = state["rng_state"]
        swarm.rng = np.random.Generator(bit_generator)
        for key in ("positions", "velocities", "pbest_positions", "pbest_costs"):
            setattr(swarm, key, np.array(state[key], dtype=float))
        swarm.best_position = np.array(state["best_position"], dtype=float)
        swarm.best_cost = float(state["best_cost"])
        swarm.n_steps = int(state["n_steps"])
        swarm.history = {
            k: [np.copy(a) for a in v] for k, v in state["history"].items()
        }
        return swarm

    def stalled(self, patience, tol=0.0):
        """True if the best cost improved by at most ``tol`` in ``patience`` steps."""
        return _stalled(self.history["best_cost"], patience, tol)


def minimize(
    func,
    bounds,
    *,
    n_particles=50,
    n_iterations=100,
    w=PSO_DEFAULTS["w"],
    c1=PSO_DEFAULTS["c1"],
    c2=PSO_DEFAULTS["c2"],
    velocity_scale=PSO_DEFAULTS["velocity_scale"],
    max_velocity=PSO_DEFAULTS["max_velocity"],
    boundary=PSO_DEFAULTS["boundary"],
    patience=None,
    tol=0.0,
    callback=None,
    random_state=None,
):
    """Minimise ``func`` over a box with global-best particle swarm optimisation.

    Parameters
    ----------
    func : callable
        ``func(X) -> costs``: receives the whole swarm, an array of shape
        (n_particles, n_dims), and returns one cost per particle, shape
        (n_particles,). NaN costs count as worst.
    bounds : sequence of (low, high) pairs or scipy.optimize.Bounds
        Finite box with ``low < high`` in every dimension.
    n_particles : int, default=50
        Number of particles.
    n_iterations : int, default=100
        Number of swarm steps; each evaluates every particle once, so at most
        ``n_particles * n_iterations`` function evaluations.
    w, c1, c2 : float, default=0.7298, 1.49618, 1.49618
        Inertia weight, cognitive and social constants.
    velocity_scale : float, default=0.5
        Initial velocities are uniform in ``±velocity_scale`` times each range.
    max_velocity : float or None, default=1.0
        Velocity clamp as a fraction of each range; None disables it.
    boundary : {"reflect", "clip"}, default="reflect"
        What happens to a particle that leaves the box, see :class:`Swarm`.
    patience : int or None, default=None
        Stop when the best cost has not improved by more than ``tol`` over the
        last ``patience`` steps. None runs all ``n_iterations``.
    tol : float, default=0.0
        Absolute improvement that counts for ``patience``.
    callback : callable or None, default=None
        ``callback(intermediate_result)`` after every step with an
        :class:`~scipy.optimize.OptimizeResult` holding x, fun, nit, nfev;
        raising :class:`StopIteration` stops the search.
    random_state : None, int, SeedSequence or numpy.random.Generator
        Seed; identical seeds give identical results.

    Returns
    -------
    res : scipy.optimize.OptimizeResult
        ``x`` (best position), ``fun`` (its cost), ``nit`` (steps), ``nfev``
        (function evaluations), ``success``, ``status`` (0: all iterations,
        1: stopped by ``patience``, 2: stopped by ``callback``), ``message``,
        and ``history``, a dict of arrays: "positions" and "velocities" of
        shape (nit, n_particles, n_dims), "costs" of shape
        (nit, n_particles) and "best_cost" (the global best per step, nit,).

    See Also
    --------
    Swarm : the same optimiser as a steppable ask/tell object.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.pso import minimize
    >>> res = minimize(lambda X: np.sum((X - 1.0) ** 2, axis=1),
    ...                bounds=[(-5, 5)] * 3, n_particles=30, n_iterations=100,
    ...                random_state=0)
    >>> np.round(res.x, 4)
    array([1., 1., 1.])
    >>> res.nit, res.nfev
    (100, 3000)
    """
    n_iterations = _check_int("n_iterations", n_iterations)
    patience = _check_int("patience", patience, allow_none=True)
    tol = _check_real("tol", tol)
    if not callable(func):
        raise TypeError(f"func must be callable; got {func!r}.")
    swarm = Swarm(
        bounds,
        n_particles=n_particles,
        w=w,
        c1=c1,
        c2=c2,
        velocity_scale=velocity_scale,
        max_velocity=max_velocity,
        boundary=boundary,
        random_state=random_state,
    )
    status, message = 0, "Maximum number of iterations reached."
    while swarm.n_steps < n_iterations:
        costs = np.asarray(func(swarm.ask()), dtype=float)
        if costs.shape != (swarm.n_particles,):
            raise ValueError(
                f"func must return one cost per particle, shape "
                f"({swarm.n_particles},); got shape {costs.shape}."
            )
        swarm.tell(costs)
        if callback is not None:
            try:
                callback(_result(swarm, 0, ""))
            except StopIteration:
                status, message = 2, "Stopped by callback."
                break
        if swarm.stalled(patience, tol):
            status = 1
            message = (
                f"Best cost did not improve by more than tol={tol} in {patience} steps."
            )
            break
    return _result(swarm, status, message, history=True)


def _result(swarm, status, message, history=False):
    res = OptimizeResult(
        x=swarm.best_position.copy(),
        fun=swarm.best_cost,
        nit=swarm.n_steps,
        nfev=swarm.n_steps * swarm.n_particles,
        success=bool(np.isfinite(swarm.best_cost)),
        status=status,
        message=message,
    )
    if history:
        res.history = {k: np.asarray(v) for k, v in swarm.history.items()}
    return res
