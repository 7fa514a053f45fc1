r"""Fixed-step classical Runge-Kutta (RK4) over a batch of robots.

With the step :math:`h` and the stage times :math:`t_k, t_k + h/2, t_k + h`,

.. math::

    k_1 = f(t_k, x_k),\; k_2 = f(t_k + \tfrac h2, x_k + \tfrac h2 k_1),\;
    k_3 = f(t_k + \tfrac h2, x_k + \tfrac h2 k_2),\; k_4 = f(t_k + h, x_k + h k_3),

    x_{k+1} = x_k + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4).

The right-hand side receives the half-step index :math:`j` of its stage
time :math:`t = j h / 2`, so that anything that depends only on time (the
desired trajectory) is computed once for the whole batch, before the loop.
"""

import numpy as np

__all__ = ["rk4_batch"]


def rk4_batch(fun, y0, n_steps, dt, observe=None):
    """Integrate ``dy/dt = fun(j, y)`` with ``n_steps`` RK4 steps of size ``dt``.

    Parameters
    ----------
    fun : callable
        ``fun(j, y) -> dy`` where ``j`` is the half-step index of the stage
        time ``j * dt / 2`` and ``y`` an array of any shape (typically
        ``(n_state, n_robots)``).
    y0 : ndarray
        Initial state (not modified).
    n_steps : int
        Number of steps.
    dt : float
        Step size.
    observe : callable, optional
        ``observe(k, y)`` is called at every grid point ``k = 0..n_steps``
        (e.g. to record positions).

    Returns
    -------
    y : ndarray
        State at ``t = n_steps * dt``.

    Examples
    --------
    >>> import numpy as np
    >>> from sklearn_qann.robot._integrate import rk4_batch
    >>> y = rk4_batch(lambda j, y: -y, np.ones(3), 100, 0.01)
    >>> bool(np.allclose(y, np.exp(-1.0), rtol=1e-9))
    True
    """
    y = np.array(y0, dtype=float, copy=True)
    half, sixth = 0.5 * dt, dt / 6.0
    if observe is not None:
        observe(0, y)
    for k in range(n_steps):
        j = 2 * k
        k1 = fun(j, y)
        k2 = fun(j + 1, y + half * k1)
        k3 = fun(j + 1, y + half * k2)
        k4 = fun(j + 2, y + dt * k3)
        k2 += k3
        k2 *= 2.0
        k1 += k2
        k1 += k4
        k1 *= sixth
        y += k1
        if observe is not None:
            observe(k + 1, y)
    return y
