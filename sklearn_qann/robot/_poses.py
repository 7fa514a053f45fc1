"""The reference run of one robot description, simulated for any constants.

:func:`simulate` computes everything a study needs (noise, features, forces)
for a batch of robots.  Fitting a robot's constants to its log needs much
less, many times over: the true poses of a few robots (a point and its
finite-difference neighbours) on the simulator's grid.  :class:`ClosedLoopRun`
holds what does not change between those calls (the path evaluated at the
half steps, the controller, the shared constants) and returns the poses of
the robots it is given, by the same integration routes as :func:`simulate`,
so that a robot's poses are :func:`simulate`'s to the bit.
"""

import numpy as np

from ._batch import check_constants, robot_table
from ._simulator import (
    _defaults,
    _integrate,
    _integrate_compiled,
    _reference_tables,
    _runs_compiled,
)

__all__ = ["ClosedLoopRun"]


class ClosedLoopRun:
    """Poses of robots running one path under one controller.

    Parameters
    ----------
    path : Path, default=None
        Desired trajectory; ``None`` uses :func:`default_path`.
    params : RobotParams, default=None
        Constants the robots share (overridden per robot by
        :meth:`poses`' arguments).
    controller : PDController, default=None
        Fixed gains; ``None`` uses the nominal tuning.
    dt : float, default=0.01
        RK4 step in s.
    n_checkpoints : int, default=20
        The run lasts a whole number of feature windows, as in
        :func:`simulate`.

    Attributes
    ----------
    time : ndarray of shape (n_times,)
        The step grid in s.
    desired_pose : ndarray of shape (n_times, 3)
        The reference's ``(X, Y, psi)`` on the grid.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot import ClosedLoopRun, simulate
    >>> run = ClosedLoopRun()
    >>> pose = run.poses([10.0, 12.0], [0.2, 0.15],
    ...                  constants={"drive_lag": [0.0, 0.02]})
    >>> pose.shape == (2, len(run.time), 3)
    True
    >>> full = simulate([12.0], [0.15], constants={"drive_lag": [0.02]})
    >>> bool(np.array_equal(pose[1], full.pose[0]))
    True
    """

    def __init__(
        self, *, path=None, params=None, controller=None, dt=0.01, n_checkpoints=20
    ):
        self.path, self.params, self.controller = _defaults(path, params, controller)
        self.dt = float(dt)
        self.n_checkpoints = int(n_checkpoints)
        self._tables = n_steps, ref = _reference_tables(self.path, dt, n_checkpoints)
        self.time = np.arange(n_steps + 1) * self.dt
        self.desired_pose = np.column_stack(
            [ref["X"][::2], ref["Y"][::2], ref["psi"][::2]]
        )

    @property
    def duration(self):
        """The run's length in s (the last grid time)."""
        return float(self.time[-1])

    def poses(self, mass, inertia, constants=None, *, _compiled=True):
        """The true poses of robots on the grid :attr:`time`.

        The private ``_compiled=False`` takes the NumPy batch for a
        :class:`PDController` too (the tests' reference: the same bits).

        Parameters
        ----------
        mass, inertia : array-like of shape (n_robots,)
            In kg and kg m^2.
        constants : dict of str to array-like, default=None
            Other per-robot :class:`RobotParams` fields, as in
            :func:`simulate`.

        Returns
        -------
        pose : ndarray of shape (n_robots, n_times, 3)
            ``(X, Y, psi)``. A robot whose state stops being finite has
            non-finite poses from then on (no error is raised: a fit tells
            such a point by its residuals).

        Raises
        ------
        ValueError
            For a constant that breaks its field's rule, naming it.
        """
        table = robot_table(self.params, check_constants(mass, inertia, constants))
        n_steps = self._tables[0]
        if _runs_compiled(self.controller, _compiled):
            states = _integrate_compiled(
                table,
                self._tables,
                self.controller,
                self.dt,
                n_steps // self.n_checkpoints,
                None,
                True,
            )[2]
        else:
            states = np.empty((n_steps + 1, 3, table.n))
            observe = lambda k, y: states.__setitem__(k, y[:3])  # noqa: E731
            _integrate(table, self._tables, self.controller, self.dt, observe)
        return np.ascontiguousarray(states[:, :3].transpose(2, 0, 1))
