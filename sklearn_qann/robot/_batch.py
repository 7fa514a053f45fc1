"""The pieces of a batch simulation that do not integrate: checks, grids, noise.

Split from :mod:`~sklearn_qann.robot._simulator`, which uses them (import
them from here): the validation of per-robot constants, the reference
tables of the path, the initial states, the running per-window error sums,
the per-robot noise streams and the detection of lost robots.
"""

from numbers import Integral

import numpy as np
from sklearn.utils import check_random_state

from ._dynamics import N_STATE, N_STATE_LAGGED
from ._params import FIELD_NAMES, INF_ALLOWED, ZERO_ALLOWED, RobotTable, field_bound

#: The columns every input has, in this order.
PARAM_NAMES = ("mass", "inertia")
#: Fields that may be given per robot besides mass and inertia.
CONSTANT_NAMES = tuple(name for name in FIELD_NAMES if name not in PARAM_NAMES)


def _rows(idx):
    idx = list(map(int, idx))
    return str(idx) if len(idx) <= 10 else f"{idx[:10]} (and {len(idx) - 10} more)"


def _bad_values(name, values):
    """The rows that break ``name``'s rule: ``(kind, rows)`` or None.

    ``kind`` is ``"nan"`` (NaN, or inf where the field must be finite),
    ``"negative"`` or ``"zero"`` (a field that must be > 0).
    """
    allowed_inf = name in INF_ALLOWED
    bad = np.isnan(values) | (~allowed_inf & np.isinf(values))
    if bad.any():
        return "nan", np.flatnonzero(bad)
    bad = values < 0
    if bad.any():
        return "negative", np.flatnonzero(bad)
    bad = values == 0
    if name not in ZERO_ALLOWED and bad.any():
        return "zero", np.flatnonzero(bad)
    return None


def check_constants(mass, inertia, constants=None):
    """``simulate``'s robots: ``mass``, ``inertia`` and ``constants`` checked.

    Returns the 1-d float arrays ``mass``, ``inertia`` and the dict of
    per-robot constants (scalars broadcast to every robot); errors name the
    field and the rows.
    """
    mass = np.atleast_1d(np.asarray(mass, dtype=float))
    inertia = np.atleast_1d(np.asarray(inertia, dtype=float))
    if mass.ndim != 1 or mass.shape != inertia.shape:
        raise ValueError(
            "mass and inertia must be 1-d and of equal length, got shapes "
            f"{mass.shape} and {inertia.shape}."
        )
    constants = {} if constants is None else dict(constants)
    for name in constants:
        if name in PARAM_NAMES:
            raise ValueError(
                f"constants must not contain {name!r}: mass and inertia are the "
                "first two arguments of simulate."
            )
        if name not in CONSTANT_NAMES:
            raise ValueError(
                f"constants has the unknown field {name!r}; RobotParams fields "
                f"are {list(CONSTANT_NAMES)}."
            )
    values = {"mass": mass, "inertia": inertia}
    for name in CONSTANT_NAMES:  # field order: the table's order
        if name not in constants:
            continue
        try:
            value = np.asarray(constants[name], dtype=float)
        except (TypeError, ValueError):
            raise ValueError(
                f"constants[{name!r}] must be numbers, got {constants[name]!r}."
            ) from None
        if value.ndim == 0:
            value = np.full(mass.shape, value)
        if value.shape != mass.shape:
            raise ValueError(
                f"constants[{name!r}] must be a scalar or 1-d of length "
                f"n_robots={mass.shape[0]}, got shape {value.shape}."
            )
        values[name] = value
    for name, value in values.items():
        bad = _bad_values(name, value)
        if bad is None:
            continue
        kind, rows = bad
        what = "NaN" if name in INF_ALLOWED else "non-finite values (NaN or inf)"
        if kind == "nan":
            msg = f"{name} contains {what} in row(s) {_rows(rows)}"
        else:
            kind = "negative" if name in ZERO_ALLOWED else "non-positive"
            msg = f"{name} must be {field_bound(name)}; {kind} values in row(s) {_rows(rows)}"
        raise ValueError(f"{msg}: {value[rows[:10]].tolist()}.")
    return values


def check_table_values(X, names):
    """Finite, non-negative, named columns, then positive: errors name the rows.

    ``names`` are the columns' fields (mass and inertia first); for an array
    ``X`` they are ``PARAM_NAMES`` and extra columns are an error, after the
    value checks that scikit-learn's common checks expect first.
    """

    def name(j):
        return names[j] if j < len(names) else f"column {j}"

    for j in range(X.shape[1]):
        field = name(j)
        bad = np.isnan(X[:, j]) | (field not in INF_ALLOWED) & np.isinf(X[:, j])
        if bad.any():
            rows = np.flatnonzero(bad)
            what = "NaN" if field in INF_ALLOWED else "non-finite values (NaN or inf)"
            raise ValueError(
                f"X contains {what} in {field}, row(s) {_rows(rows)}: "
                f"{X[rows[:10], j].tolist()}."
            )
    for j in range(X.shape[1]):
        bad = np.flatnonzero(X[:, j] < 0)
        if bad.size:
            raise ValueError(
                f"Negative values in data: {name(j)} must be {field_bound(name(j))}, "
                f"got {X[bad[:10], j].tolist()} in row(s) {_rows(bad)}."
            )
    if X.shape[1] != len(names):
        raise ValueError(
            f"X must have 2 columns (mass, inertia); got n_features = {X.shape[1]}. "
            "Other per-robot constants come as named columns of a DataFrame "
            f"(any of {list(CONSTANT_NAMES)})."
        )
    for j in range(X.shape[1]):
        if name(j) in ZERO_ALLOWED:
            continue
        bad = np.flatnonzero(X[:, j] == 0)
        if bad.size:
            raise ValueError(f"{name(j)} must be > 0, got zero in row(s) {_rows(bad)}.")


def check_columns(names, what="X"):
    """Mass and inertia, and otherwise only RobotParams fields, each once."""
    names = [str(c) for c in names]
    missing = [c for c in PARAM_NAMES if c not in names]
    extra = [c for c in names if c not in FIELD_NAMES]
    duplicated = sorted({c for c in names if names.count(c) > 1})
    if missing or extra or duplicated:
        raise ValueError(
            f"{what} must have the columns {list(PARAM_NAMES)} and optionally any "
            f"other RobotParams field; missing {missing}, unexpected {extra}"
            + (f", duplicated {duplicated}" if duplicated else "")
            + f", got {names}. The fields: {list(FIELD_NAMES)}."
        )
    # The canonical order: mass, inertia, then the fields' order.
    return [c for c in FIELD_NAMES if c in names]


def _n_steps(path, dt, n_checkpoints):
    """The run's steps: the path's duration rounded up to whole windows."""
    n_steps = n_checkpoints * int(np.ceil(path.duration / (dt * n_checkpoints) - 1e-9))
    if n_steps * dt > path.duration + 1.0:
        # Rounding up to whole windows must stay on the path's short extension.
        raise ValueError(
            f"dt={dt} with n_checkpoints={n_checkpoints} rounds the run up to "
            f"{n_steps * dt:.3f} s, more than 1 s beyond the path's duration "
            f"{path.duration:.3f} s; use a smaller dt or fewer checkpoints."
        )
    return n_steps


def _reference_tables(path, dt, n_checkpoints):
    """``(n_steps, ref)``: the run's steps and the path at every half step."""
    n_steps = _n_steps(path, dt, n_checkpoints)
    ref = path.evaluate(np.arange(2 * n_steps + 1) * (0.5 * dt))
    ref["cos"], ref["sin"] = np.cos(ref["psi"]), np.sin(ref["psi"])
    return n_steps, ref


_REF_KEYS = ("X", "Y", "cos", "sin", "speed", "curvature", "yaw_rate")


def _initial_state(ref):
    """Every robot starts on the path's first pose, at its speed and yaw rate."""
    return np.array(
        [
            ref["X"][0],
            ref["Y"][0],
            ref["psi"][0],
            ref["speed"][0],
            0.0,
            ref["yaw_rate"][0],
        ]
    )


def _initial_states(ref, table, controller, n_state):
    """The state of every robot at t = 0, shape ``(n_state, n)``.

    With actuator lags (8 rows) the actuators start at the saturated
    commands of the initial state, so that they start at rest
    (:math:`\\dot F = \\dot\\delta = 0` at t = 0) and every robot's start is
    steady. The commands are computed once here, for both routes.
    """
    y0 = np.repeat(_initial_state(ref)[:, None], table.n, axis=1)
    if n_state == N_STATE:
        return y0
    stage = tuple(float(ref[k][0]) for k in _REF_KEYS)
    command = controller(stage, y0, table, (np.cos(y0[2]), np.sin(y0[2])))
    return np.vstack([y0, command])


def _n_state(table):
    return N_STATE_LAGGED if table.lagged else N_STATE


class _ErrorWindows:
    """Per-window sums of the squared measured position error, step by step.

    One running sum per window and robot, added to in time order: the
    features need no trajectory in memory, and each robot's arithmetic is
    the same whatever batch it is simulated in (no reductions across robots
    or over an array axis whose summation order depends on the layout).
    """

    def __init__(self, n_steps, ref, n_checkpoints, n, noise):
        self.xd, self.yd = ref["X"][::2].tolist(), ref["Y"][::2].tolist()
        self.per_window = n_steps // n_checkpoints
        self.sums = np.zeros((n_checkpoints, n))
        self.worst = np.zeros(n)  # largest true squared error, NaN if lost
        self.noise = noise  # (n_t, 2, n) or None

    def add(self, k, x, y):
        with np.errstate(over="ignore", invalid="ignore"):
            ex, ey = self.xd[k] - x, self.yd[k] - y
            self.worst = np.maximum(self.worst, ex * ex + ey * ey)
            if self.noise is not None:
                ex = self.xd[k] - (x + self.noise[k, 0])
                ey = self.yd[k] - (y + self.noise[k, 1])
            if k:  # sample 0 (t = 0) is in no window
                self.sums[(k - 1) // self.per_window] += ex * ex + ey * ey

    def features(self, cumulative):
        windows = self.sums / self.per_window
        if cumulative:
            windows = (
                np.cumsum(windows, axis=0) / np.arange(1, windows.shape[0] + 1)[:, None]
            )
        return np.sqrt(windows).T


def _noise_entropy(random_state):
    """The integer that seeds every robot's noise stream for one call."""
    if isinstance(random_state, Integral) and not isinstance(random_state, bool):
        return int(random_state)
    # None or a RandomState: one draw per call.
    return int(check_random_state(random_state).randint(np.iinfo(np.int32).max))


def _robot_noise(entropy, mass, inertia, n_t, noise_std, heading_noise_std=0.0):
    """Each robot's measurement noise from its own stream.

    Robot i's stream is seeded by ``SeedSequence([entropy, bits(mass_i),
    bits(inertia_i)])`` (the float64 bit patterns): its noise depends on the
    seed and on its own mass and inertia only, never on the table, the batch
    or the chunk it is simulated in, nor on its other constants (robots that
    differ only in those share their noise). Position noise is drawn first,
    then the heading noise, so features and logs agree for a seed.
    """
    n = mass.shape[0]
    bits = np.column_stack([mass, inertia]).astype(np.float64).view(np.uint64)
    xy = np.empty((n_t, 2, n))
    psi = np.empty((n_t, n)) if heading_noise_std > 0 else None
    for i in range(n):
        rng = np.random.default_rng([entropy, int(bits[i, 0]), int(bits[i, 1])])
        xy[:, :, i] = noise_std * rng.standard_normal((n_t, 2))
        if psi is not None:
            psi[:, i] = heading_noise_std * rng.standard_normal(n_t)
    return xy, psi


def _check_divergence(table, worst, max_tracking_error, offset=0):
    lost = np.flatnonzero(~(worst <= max_tracking_error**2))  # NaN counts as lost
    if lost.size:
        pairs = [(float(table.mass[i]), float(table.inertia[i])) for i in lost[:10]]
        others = [c for c in table.per_robot if c not in PARAM_NAMES]
        more = "".join(
            f", {c}: {getattr(table, c)[lost[:10]].tolist()}" for c in others
        )
        raise ValueError(
            f"Robot(s) in row(s) {_rows(lost + offset)} lost the path (position error above "
            f"max_tracking_error={max_tracking_error} m or a non-finite state); "
            f"their (mass, inertia): {pairs}{more}. Use parameters inside the "
            "scenario's design ranges, a gentler path, other controller gains, or a "
            "smaller dt (RK4 is unstable for stiff tyre modes at large steps)."
        )


def robot_table(params, values):
    """The :class:`RobotTable` of checked per-robot ``values`` (mass first)."""
    return RobotTable(params, values["mass"].shape[0], values)
