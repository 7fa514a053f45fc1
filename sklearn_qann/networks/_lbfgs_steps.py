"""L-BFGS for many members at once, one member's step at a time, compiled.

SciPy's L-BFGS-B is a reverse-communication loop: it asks for the loss and
gradient at a point, and is called again with them. Here that loop is kept
per member as explicit state (a few arrays with a leading member axis), so
that the evaluations of all members are one population pass
(:mod:`._fused`) and only the bookkeeping between two passes runs member by
member: :func:`advance` takes every live member's loss and gradient at the
point it asked for, and either asks for the next point or ends the member.

For problems without bounds (the networks' weights have none) L-BFGS-B
reduces to the textbook method, which is what this follows, step for step:
the same first step (``1 / ||g||`` along ``-g``), the same search direction
(the inverse-Hessian product of the last ``m`` corrections, scaled by
``s'y / y'y``; the two-loop recursion computes it), the same Moré-Thuente line
search (MINPACK-2's ``dcsrch`` with ``ftol = 1e-3``, ``gtol = 0.9``,
``xtol = 0.1``, at most ``maxls`` trials), the same skipped updates, the same
restart of the memory after a failed search and the same stopping tests, in
the order SciPy's driver makes them. Only rounding differs (a two-loop
recursion in place of the compact representation), so the iterates agree
with SciPy's to rounding until the two runs' rounding has grown, as the
tests check.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Exact IEEE arithmetic, as the C code: no fast-math, no zero-division checks.
_OPTIONS = dict(error_model="numpy", nogil=True, cache=True)
# The direction's dot products and updates may be reordered into vectors
# (their rounding differs from SciPy's BLAS calls anyway).
_VECTOR = dict(_OPTIONS, fastmath={"reassoc", "contract", "nsz"})

# Member phases.
START, SEARCH, DONE = 0, 1, 2
# How a member ended (``ints[:, STATUS]``).
RUNNING, CONVERGED, MAX_ITER, STALLED, ABNORMAL, BAD_START = range(6)

# Integer state, one row per member.
PHASE, STATUS, ITER, NFEV, IFUN, COL, HEAD = range(7)
N_INTS = 7
# Float state, one row per member.
F, FOLD, GD, GDOLD, STP, THETA, STPMAX = range(7)
N_FLOATS = 7
# Line-search state (dcsrch's saved variables), one row per member.
BRACKT, STAGE, FINIT, GINIT, GTEST, WIDTH, WIDTH1 = range(7)
STX, FX, GX, STY, FY, GY, STMIN, STMAX = range(7, 15)
N_SEARCH = 15

# Moré-Thuente's constants in L-BFGS-B.
_FTOL, _GTOL, _XTOL = 1e-3, 0.9, 0.1
_XTRAPL, _XTRAPU = 1.1, 4.0
_BIG = 1e10
_EPS = np.finfo(np.float64).eps

# dcsrch's answers.
_FG, _CONVERGENCE, _WARNING = 0, 1, 2


@njit(**_OPTIONS)
def _fmax(a, b):  # C's fmax: a NaN loses
    if a != a:
        return b
    if b != b:
        return a
    return a if a > b else b


@njit(**_OPTIONS)
def _fmin(a, b):
    if a != a:
        return b
    if b != b:
        return a
    return a if a < b else b


@njit(**_OPTIONS)
def _dcstep(stx, fx, dx, sty, fy, dy, stp, fp, dp, brackt, stpmin, stpmax):
    """One safeguarded step of Moré and Thuente; returns the updated interval."""
    sgnd = dp * (dx / abs(dx))
    if fp > fx:
        # A higher value: the minimum is bracketed.
        theta = 3.0 * (fx - fp) / (stp - stx) + dx + dp
        s = _fmax(abs(theta), _fmax(abs(dx), abs(dp)))
        gamma = s * np.sqrt((theta / s) ** 2 - (dx / s) * (dp / s))
        if stp < stx:
            gamma = -gamma
        p = (gamma - dx) + theta
        q = ((gamma - dx) + gamma) + dp
        r = p / q
        stpc = stx + r * (stp - stx)
        stpq = stx + ((dx / ((fx - fp) / (stp - stx) + dx)) / 2.0) * (stp - stx)
        if abs(stpc - stx) < abs(stpq - stx):
            stpf = stpc
        else:
            stpf = stpc + (stpq - stpc) / 2.0
        brackt = True
    elif sgnd < 0.0:
        # A lower value, derivatives of opposite signs: bracketed too.
        theta = 3.0 * (fx - fp) / (stp - stx) + dx + dp
        s = _fmax(abs(theta), _fmax(abs(dx), abs(dp)))
        gamma = s * np.sqrt((theta / s) ** 2 - (dx / s) * (dp / s))
        if stp > stx:
            gamma = -gamma
        p = (gamma - dp) + theta
        q = ((gamma - dp) + gamma) + dx
        r = p / q
        stpc = stp + r * (stx - stp)
        stpq = stp + (dp / (dp - dx)) * (stx - stp)
        if abs(stpc - stp) > abs(stpq - stp):
            stpf = stpc
        else:
            stpf = stpq
        brackt = True
    elif abs(dp) < abs(dx):
        # Same signs, and the derivative's magnitude decreases.
        theta = 3.0 * (fx - fp) / (stp - stx) + dx + dp
        s = _fmax(abs(theta), _fmax(abs(dx), abs(dp)))
        gamma = s * np.sqrt(_fmax(0.0, (theta / s) ** 2 - (dx / s) * (dp / s)))
        if stp > stx:
            gamma = -gamma
        p = (gamma - dp) + theta
        q = (gamma + (dx - dp)) + gamma
        r = p / q
        if r < 0.0 and gamma != 0.0:
            stpc = stp + r * (stx - stp)
        elif stp > stx:
            stpc = stpmax
        else:
            stpc = stpmin
        stpq = stp + (dp / (dp - dx)) * (stx - stp)
        if brackt:
            if abs(stpc - stp) < abs(stpq - stp):
                stpf = stpc
            else:
                stpf = stpq
            if stp > stx:
                stpf = _fmin(stp + 0.66 * (sty - stp), stpf)
            else:
                stpf = _fmax(stp + 0.66 * (sty - stp), stpf)
        else:
            if abs(stpc - stp) > abs(stpq - stp):
                stpf = stpc
            else:
                stpf = stpq
            stpf = _fmin(stpmax, stpf)
            stpf = _fmax(stpmin, stpf)
    else:
        # Same signs, the magnitude does not decrease.
        if brackt:
            theta = 3.0 * (fp - fy) / (sty - stp) + dy + dp
            s = _fmax(abs(theta), _fmax(abs(dy), abs(dp)))
            gamma = s * np.sqrt((theta / s) ** 2 - (dy / s) * (dp / s))
            if stp > sty:
                gamma = -gamma
            p = (gamma - dp) + theta
            q = ((gamma - dp) + gamma) + dy
            r = p / q
            stpf = stp + r * (sty - stp)
        elif stp > stx:
            stpf = stpmax
        else:
            stpf = stpmin
    if fp > fx:
        sty, fy, dy = stp, fp, dp
    else:
        if sgnd < 0.0:
            sty, fy, dy = stx, fx, dx
        stx, fx, dx = stp, fp, dp
    return stx, fx, dx, sty, fy, dy, stpf, brackt


@njit(**_OPTIONS)
def _search_start(ls, f, g, stp):
    """dcsrch's START: the interval is the origin; the first trial is ``stp``."""
    ls[BRACKT] = 0.0
    ls[STAGE] = 1.0
    ls[FINIT] = f
    ls[GINIT] = g
    ls[GTEST] = _FTOL * g
    ls[WIDTH] = _BIG  # stpmax - stpmin
    ls[WIDTH1] = _BIG / 0.5
    ls[STX] = 0.0
    ls[FX] = f
    ls[GX] = g
    ls[STY] = 0.0
    ls[FY] = f
    ls[GY] = g
    ls[STMIN] = 0.0
    ls[STMAX] = stp + _XTRAPU * stp


@njit(**_OPTIONS)
def _search_step(ls, f, g, stp, stpmax):
    """dcsrch after an evaluation at ``stp``; returns ``(answer, next stp)``."""
    stpmin = 0.0
    brackt = ls[BRACKT] != 0.0
    gtest, ginit = ls[GTEST], ls[GINIT]
    ftest = ls[FINIT] + stp * gtest
    if ls[STAGE] == 1.0 and f <= ftest and g >= 0.0:
        ls[STAGE] = 2.0
    answer = _FG
    if brackt and (stp <= ls[STMIN] or stp >= ls[STMAX]):
        answer = _WARNING  # rounding errors prevent progress
    if brackt and ls[STMAX] - ls[STMIN] <= _XTOL * ls[STMAX]:
        answer = _WARNING  # xtol test satisfied
    if stp == stpmax and f <= ftest and g <= gtest:
        answer = _WARNING
    if stp == stpmin and (f > ftest or g >= gtest):
        answer = _WARNING
    if f <= ftest and abs(g) <= _GTOL * (-ginit):
        answer = _CONVERGENCE
    if answer != _FG:
        return answer, stp
    stx, fx, gx = ls[STX], ls[FX], ls[GX]
    sty, fy, gy = ls[STY], ls[FY], ls[GY]
    stmin, stmax = ls[STMIN], ls[STMAX]
    if ls[STAGE] == 1.0 and f <= fx and f > ftest:
        # The modified function, psi = f - ftol * stp * g0, in the first stage.
        stx, fxm, gxm, sty, fym, gym, stp, brackt = _dcstep(
            stx,
            fx - stx * gtest,
            gx - gtest,
            sty,
            fy - sty * gtest,
            gy - gtest,
            stp,
            f - stp * gtest,
            g - gtest,
            brackt,
            stmin,
            stmax,
        )
        fx, fy = fxm + stx * gtest, fym + sty * gtest
        gx, gy = gxm + gtest, gym + gtest
    else:
        stx, fx, gx, sty, fy, gy, stp, brackt = _dcstep(
            stx, fx, gx, sty, fy, gy, stp, f, g, brackt, stmin, stmax
        )
    if brackt:
        # Bisect when the interval did not shrink enough.
        if abs(sty - stx) >= 0.66 * ls[WIDTH1]:
            stp = stx + 0.5 * (sty - stx)
        ls[WIDTH1] = ls[WIDTH]
        ls[WIDTH] = abs(sty - stx)
        stmin, stmax = _fmin(stx, sty), _fmax(stx, sty)
    else:
        stmin = stp + _XTRAPL * (stp - stx)
        stmax = stp + _XTRAPU * (stp - stx)
    stp = _fmin(_fmax(stp, stpmin), stpmax)
    if brackt and (stp <= stmin or stp >= stmax or stmax - stmin <= _XTOL * stmax):
        stp = stx  # no progress left: back to the best point
    ls[BRACKT] = 1.0 if brackt else 0.0
    ls[STX], ls[FX], ls[GX] = stx, fx, gx
    ls[STY], ls[FY], ls[GY] = sty, fy, gy
    ls[STMIN], ls[STMAX] = stmin, stmax
    return _FG, stp


@njit(**_VECTOR)
def _dot(a, b):
    total = 0.0
    for i in range(a.shape[0]):
        total += a[i] * b[i]
    return total


@njit(**_VECTOR)
def _direction(g, S, Y, SY, col, head, theta, d):
    """``d = -H g``: L-BFGS's inverse Hessian of the ``col`` stored pairs."""
    m, n = S.shape
    # Explicit loops: no temporaries in the innermost work of every iteration.
    for i in range(n):
        d[i] = g[i]
    a = np.empty(col)
    for j in range(col - 1, -1, -1):
        k = (head + j) % m
        a[j] = _dot(S[k], d) / SY[k]
        Yk = Y[k]
        for i in range(n):
            d[i] -= a[j] * Yk[i]
    if col > 0:
        for i in range(n):
            d[i] /= theta
    for j in range(col):
        k = (head + j) % m
        c = a[j] - _dot(Y[k], d) / SY[k]
        Sk = S[k]
        for i in range(n):
            d[i] += c * Sk[i]
    for i in range(n):
        d[i] = -d[i]


@njit(**_OPTIONS)
def _begin_search(x, g, t, r, d, fl, it, ls):
    """lnsrlb's start from the accepted point; False when ``d`` is no descent."""
    dnorm = np.sqrt(_dot(d, d))
    fl[STPMAX] = _BIG
    stp = _fmin(1.0 / dnorm, _BIG) if it[ITER] == 0 else 1.0
    t[:] = x
    r[:] = g
    fl[FOLD] = fl[F]
    gd = _dot(g, d)
    fl[GD] = gd
    fl[GDOLD] = gd
    if not gd < 0.0:
        return False
    _search_start(ls, fl[F], gd, stp)
    fl[STP] = stp
    it[IFUN] = 1
    _take_step(x, t, d, stp)
    return True


@njit(**_OPTIONS)
def _take_step(x, t, d, stp):
    if stp == 1.0:
        for i in range(x.shape[0]):
            x[i] = t[i] + d[i]
    else:
        for i in range(x.shape[0]):
            x[i] = stp * d[i] + t[i]


@njit(**_OPTIONS)
def _restart_or_fail(x, g, t, r, d, fl, it, ls):
    """A failed search: back to its start; then steepest descent, or the end."""
    x[:] = t
    g[:] = r
    fl[F] = fl[FOLD]
    if it[COL] == 0:
        it[PHASE], it[STATUS] = DONE, ABNORMAL
        return
    it[COL], it[HEAD] = 0, 0
    fl[THETA] = 1.0
    d[:] = -g
    if not _begin_search(x, g, t, r, d, fl, it, ls):
        # Not even -g descends (a zero gradient): nothing is left to try.
        it[PHASE], it[STATUS] = DONE, ABNORMAL


@njit(**_OPTIONS)
def advance(
    live,
    f_eval,
    g_eval,
    rmse_eval,
    x,
    g,
    t,
    r,
    d,
    S,
    Y,
    SY,
    ints,
    floats,
    search,
    losses,
    rmses,
    max_iter,
    max_fun,
    tol,
    patience,
    pgtol,
    factr_tol,
    maxls,
):
    """Feed every live member its evaluation; each asks for a point or ends.

    ``live[i]`` is the member whose loss, gradient and RMSE at ``x[live[i]]``
    are ``f_eval[i]``, ``g_eval[i]`` and ``rmse_eval[i]``. A member that asks
    for another evaluation leaves the point in its row of ``x``; one that ends
    leaves its final point there and ``ints[p, PHASE] = DONE``.
    """
    for i in range(live.shape[0]):
        p = live[i]
        it, fl, ls = ints[p], floats[p], search[p]
        xp, gp, tp, rp, dp = x[p], g[p], t[p], r[p], d[p]
        gp[:] = g_eval[i]
        fl[F] = f_eval[i]
        it[NFEV] += 1
        if it[PHASE] == START:
            if not np.isfinite(fl[F]):
                it[PHASE], it[STATUS] = DONE, BAD_START
                continue
            if np.max(np.abs(gp)) <= pgtol:
                it[PHASE], it[STATUS] = DONE, CONVERGED
                continue
            it[PHASE] = SEARCH
            dp[:] = -gp
            if not _begin_search(xp, gp, tp, rp, dp, fl, it, ls):
                _restart_or_fail(xp, gp, tp, rp, dp, fl, it, ls)
            continue

        gd = _dot(gp, dp)
        fl[GD] = gd
        answer, stp = _search_step(ls, fl[F], gd, fl[STP], fl[STPMAX])
        fl[STP] = stp
        if answer == _FG:
            it[IFUN] += 1
            _take_step(xp, tp, dp, stp)
            if it[IFUN] - 1 >= maxls:
                _restart_or_fail(xp, gp, tp, rp, dp, fl, it, ls)
            continue

        # A new iterate: what SciPy's driver and the estimator's callback see.
        it[ITER] += 1
        k = it[ITER]
        losses[k - 1, p] = fl[F]
        rmses[k - 1, p] = rmse_eval[i]
        if k > patience:
            before = losses[k - 1 - patience, p]
            if before - fl[F] <= tol * abs(before):
                it[PHASE], it[STATUS] = DONE, STALLED
                continue
        if k >= max_iter or it[NFEV] > max_fun:
            it[PHASE], it[STATUS] = DONE, MAX_ITER
            continue
        # L-BFGS-B's own tests, then the update of the memory.
        if np.max(np.abs(gp)) <= pgtol:
            it[PHASE], it[STATUS] = DONE, CONVERGED
            continue
        fold, f = fl[FOLD], fl[F]
        if fold - f <= factr_tol * _fmax(_fmax(abs(fold), abs(f)), 1.0):
            it[PHASE], it[STATUS] = DONE, CONVERGED
            continue
        for j in range(rp.shape[0]):
            rp[j] = gp[j] - rp[j]  # y
        rr = _dot(rp, rp)
        if stp == 1.0:
            dr = gd - fl[GDOLD]
            ddum = -fl[GDOLD]
        else:
            dr = (gd - fl[GDOLD]) * stp
            dp *= stp  # s
            ddum = -fl[GDOLD] * stp
        if dr > _EPS * ddum:
            m = S.shape[1]
            col, head = it[COL], it[HEAD]
            if col < m:
                slot = (head + col) % m
                it[COL] = col + 1
            else:
                slot = head
                it[HEAD] = (head + 1) % m
            S[p, slot] = dp
            Y[p, slot] = rp
            SY[p, slot] = dr
            fl[THETA] = rr / dr
        _direction(gp, S[p], Y[p], SY[p], it[COL], it[HEAD], fl[THETA], dp)
        if not _begin_search(xp, gp, tp, rp, dp, fl, it, ls):
            _restart_or_fail(xp, gp, tp, rp, dp, fl, it, ls)
