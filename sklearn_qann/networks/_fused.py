"""Fused numba kernels for networks of one hidden layer, one or many at once.

The plain kernels of :mod:`._network` make a NumPy temporary for every step of
every activation: on the paper's 20-20-2 network the memory traffic of those
temporaries and NumPy's scalar ``exp`` cost more than the arithmetic. Here one
compiled pass per block of samples computes the hidden activations and their
derivatives, the output layer, the residual and the backward pass through
both activations while the block is in cache; the two wide products (``X @
W1`` and ``X.T @ delta``) stay with BLAS.

A *population* of ``P`` networks of the same architecture, trained on the
same ``X``, is laid out member by member with each first layer transposed,
so that the hidden pre-activations of all members are one ``(P * H,
n_samples)`` product and every compiled loop runs over the samples of a
block, contiguous in memory, with the weights as scalars. ``P = 1`` is a
single network.

The transcendentals are polynomials that the compiler vectorises:
``exp(-|z|)`` by Cody-Waite range reduction and a Taylor polynomial whose
power of two is assembled from its exponent bits in registers, and the sine
and cosine of the qubit angle by Taylor polynomials; in float32 the
sigmoid's reciprocal is the CPU's estimate and a Newton step
(:mod:`._intrinsics`). Their degrees follow the dtype (13,
15 and 16 in float64; 7, 9 and 10 in float32), so that in float64 they are
within a few ulp of NumPy's and the results equal the plain kernels' to
rounding, and in float32 within a few float32 ulp. Every kernel is compiled
for float64 and float32 on first use and cached on disk, 512 bits wide on
CPUs with AVX-512 (:mod:`._vector_width`). Inside the two passes subnormal
numbers are flushed to zero (:mod:`._denormals`): large pre-activations
make ``exp(-|z|)``'s products subnormal, and the CPU's assists for them
once made the float32 pass 19 times slower.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from . import _network
from ._denormals import flush_subnormals, restore_subnormals
from ._intrinsics import approximate_reciprocal, estimate_reciprocals, power_of_two
from ._vector_width import prefer_vector_width

#: Activation name -> the integer code the compiled kernels branch on.
CODES = {
    "identity": 0,
    "relu": 1,
    "logistic": 2,
    "tanh": 3,
    "qsigmoid": 4,
    "qrelu": 5,
    "qlinear": 6,
}


def _without_reference_counts():
    """numba's option that compiles a function without its runtime (NRT).

    The kernels allocate nothing, but every row or block they slice is an
    array view whose reference count numba raises and lowers with atomic
    instructions: about 10 pairs per hidden unit and block, each a full
    memory barrier in the middle of the streaming loops. Without the runtime
    the views are plain pointers, with bit-identical results (the gain is
    in docs/performance.md). The option is numba's internal
    ``_nrt``; where a numba release lacks it, the kernels keep the runtime.
    """
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:  # pragma: no cover - numba's layout changed
        return {}
    return {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}


# Contraction to FMA and no signed zeros only: no reassociation, so sums keep
# the plain kernels' order up to the FMA rounding. error_model="numpy" drops
# the zero-division checks that would stop the loops from vectorising.
_OPTIONS = dict(
    fastmath={"nsz", "contract"},
    error_model="numpy",
    nogil=True,
    cache=True,
    **_without_reference_counts(),
)

# Layout of the constants vector: every constant is read from it, so that one
# source compiles to float32 code for float32 arrays (a Python float literal
# would promote the loops to float64).
_LOG2E, _LN2_HI, _LN2_LO, _EXP_FLOOR, _PI, _HALF_PI, _HALF = range(7)
_EXP0 = 7  # 14 Taylor coefficients of exp: 1/k!, k = 0..13
_SIN0 = _EXP0 + 14  # 8 Taylor coefficients of sin: (-1)^k/(2k+1)!
_COS0 = _SIN0 + 8  # 9 Taylor coefficients of cos: (-1)^k/(2k)!


def kernel_constants(dtype):
    """``(constants, exponent bias, mantissa bits)`` for ``dtype``."""
    dtype = np.dtype(dtype)
    if dtype == np.float64:
        # Cody & Waite's split of ln 2: hi has trailing zero bits, so n * hi
        # is exact for the exponents that occur.
        ln2_hi, ln2_lo = 6.93147180369123816490e-01, 1.90821492927058770002e-10
        floor, bias, bits = -708.0, 1023, 52
    elif dtype == np.float32:
        ln2_hi, ln2_lo = 0.693145751953125, 1.428606765330187e-06
        floor, bias, bits = -87.0, 127, 23
    else:
        raise TypeError(
            f"The fused kernels compute in float32 or float64, not {dtype}."
        )
    values = [1 / math.log(2), ln2_hi, ln2_lo, floor, math.pi, math.pi / 2, 0.5]
    values += [1 / math.factorial(k) for k in range(14)]
    values += [(-1) ** k / math.factorial(2 * k + 1) for k in range(8)]
    values += [(-1) ** k / math.factorial(2 * k) for k in range(9)]
    return np.array(values, dtype=dtype), bias, bits


class Scratch:
    """Buffers for one block of :data:`ROWS` samples, shared by all members.

    The pass works on one member and one block of samples at a time, so the
    buffers do not grow with the population.
    """

    def __init__(self, n_hidden, n_outputs, dtype, rows=None):
        self.constants, self.bias, self.bits = kernel_constants(dtype)
        rows = ROWS if rows is None else rows
        self.a_h = np.empty((n_hidden, rows), dtype)
        self.d_h = np.empty((n_hidden, rows), dtype)
        self.z_o = np.empty((n_outputs, rows), dtype)
        self.a_o = np.empty((n_outputs, rows), dtype)
        self.d_o = np.empty((n_outputs, rows), dtype)

    def buffers(self):
        return (
            self.a_h,
            self.d_h,
            self.z_o,
            self.a_o,
            self.d_o,
            self.constants,
            self.bias,
            self.bits,
        )


# The polynomials' degrees depend on the dtype: float32 needs about half the
# terms of float64 for the same few-ulp accuracy. Each helper is an overload
# so that numba picks the degree when it compiles for a dtype.


def _exp_poly(r, c):  # exp(r) for |r| <= ln(2) / 2
    raise NotImplementedError


def _sin_poly(u, u2, c):  # sin(u) for 0 < u <= pi / 4, u2 = u * u
    raise NotImplementedError


def _cos_poly(u2, c):  # cos(u) for 0 < u <= pi / 4
    raise NotImplementedError


def _reciprocal(x, c):  # 1 / x for 1 <= x <= 2
    raise NotImplementedError


@overload(_reciprocal, inline="always")
def _reciprocal_impl(x, c):
    if x == types.float32:  # the CPU's estimate and a Newton step: 1-2 ulp

        def impl(x, c):
            return approximate_reciprocal(x)

        return impl

    def impl(x, c):
        return c[_EXP0] / x

    return impl


@overload(_exp_poly, inline="always")
def _exp_poly_impl(r, c):
    if r == types.float32:  # degree 7: error r^8 / 8! < 6e-9

        def impl(r, c):
            p = c[_EXP0 + 6] + r * c[_EXP0 + 7]
            p = c[_EXP0 + 5] + r * p
            p = c[_EXP0 + 4] + r * p
            p = c[_EXP0 + 3] + r * p
            p = c[_EXP0 + 2] + r * p
            p = c[_EXP0 + 1] + r * p
            return c[_EXP0] + r * p

        return impl

    def impl(r, c):  # degree 13: error r^14 / 14! < 4e-18
        p = c[_EXP0 + 12] + r * c[_EXP0 + 13]
        p = c[_EXP0 + 11] + r * p
        p = c[_EXP0 + 10] + r * p
        p = c[_EXP0 + 9] + r * p
        p = c[_EXP0 + 8] + r * p
        p = c[_EXP0 + 7] + r * p
        p = c[_EXP0 + 6] + r * p
        p = c[_EXP0 + 5] + r * p
        p = c[_EXP0 + 4] + r * p
        p = c[_EXP0 + 3] + r * p
        p = c[_EXP0 + 2] + r * p
        p = c[_EXP0 + 1] + r * p
        return c[_EXP0] + r * p

    return impl


@overload(_sin_poly, inline="always")
def _sin_poly_impl(u, u2, c):
    if u == types.float32:  # to u^9: error u^11 / 11! < 2e-9

        def impl(u, u2, c):
            q = c[_SIN0 + 3] + u2 * c[_SIN0 + 4]
            q = c[_SIN0 + 2] + u2 * q
            q = c[_SIN0 + 1] + u2 * q
            return u + u * (u2 * q)

        return impl

    def impl(u, u2, c):  # to u^15: error u^17 / 17! < 4e-17
        q = c[_SIN0 + 6] + u2 * c[_SIN0 + 7]
        q = c[_SIN0 + 5] + u2 * q
        q = c[_SIN0 + 4] + u2 * q
        q = c[_SIN0 + 3] + u2 * q
        q = c[_SIN0 + 2] + u2 * q
        q = c[_SIN0 + 1] + u2 * q
        return u + u * (u2 * q)

    return impl


@overload(_cos_poly, inline="always")
def _cos_poly_impl(u2, c):
    if u2 == types.float32:  # to u^10: error u^12 / 12! < 2e-10

        def impl(u2, c):
            q = c[_COS0 + 4] + u2 * c[_COS0 + 5]
            q = c[_COS0 + 3] + u2 * q
            q = c[_COS0 + 2] + u2 * q
            q = c[_COS0 + 1] + u2 * q
            return c[_COS0] + u2 * q

        return impl

    def impl(u2, c):  # to u^16: error u^18 / 18! < 2e-18
        q = c[_COS0 + 7] + u2 * c[_COS0 + 8]
        q = c[_COS0 + 6] + u2 * q
        q = c[_COS0 + 5] + u2 * q
        q = c[_COS0 + 4] + u2 * q
        q = c[_COS0 + 3] + u2 * q
        q = c[_COS0 + 2] + u2 * q
        q = c[_COS0 + 1] + u2 * q
        return c[_COS0] + u2 * q

    return impl


@njit(inline="always", **_OPTIONS)
def _exp_neg_abs(z, out, c, bias, bits):
    """``out = exp(-|z|)`` (flushed to the smallest normal number below the floor)."""
    log2e, hi, lo, floor, half = (
        c[_LOG2E],
        c[_LN2_HI],
        c[_LN2_LO],
        c[_EXP_FLOOR],
        c[_HALF],
    )
    n = z.shape[0]
    for i in range(n):
        x = max(-abs(z[i]), floor)
        k = np.trunc(x * log2e - half)  # x <= 0: truncating (t - 1/2) rounds t
        r = (x - k * hi) - k * lo  # |r| <= ln(2) / 2
        out[i] = _exp_poly(r, c) * power_of_two(k, bias, bits)


@njit(inline="always", **_OPTIONS)
def activate(code, z, a, d, c, bias, bits):
    """``a = f(z)`` and ``d = f'(z)`` for the activation ``code``, elementwise."""
    n = z.shape[0]
    one = c[_EXP0]
    zero = one - one
    if code == 0:  # identity
        for i in range(n):
            a[i] = z[i]
            d[i] = one
        return
    if code == 1:  # relu, sub-gradient 0 at 0
        for i in range(n):
            x = z[i]
            pos = x > 0
            a[i] = x if pos else zero
            d[i] = one if pos else zero
        return
    _exp_neg_abs(z, a, c, bias, bits)  # a = exp(-|z|)
    if code == 2:  # logistic: sigmoid(|z|) = 1 / (1 + e), sigmoid(-|z|) = e / (1 + e)
        for i in range(n):
            e = a[i]
            r = _reciprocal(one + e, c)
            s = e * r
            a[i] = r if z[i] >= 0 else s
            d[i] = r * s
        return
    if code == 3:  # tanh(|z|) = (1 - e^2) / (1 + e^2)
        for i in range(n):
            e = a[i] * a[i]
            t = (one - e) / (one + e)
            t = t if z[i] >= 0 else -t
            a[i] = t
            d[i] = one - t * t
        return
    pi, half_pi = c[_PI], c[_HALF_PI]
    for i in range(n):
        # The qubit angle's smaller sine, as in _activations._half_angle_terms.
        e = a[i]
        r = _reciprocal(one + e, c)  # sigmoid(|z|)
        s = e * r  # sigmoid(-|z|)
        u = s * half_pi  # in (0, pi/4]
        u2 = u * u
        small = _sin_poly(u, u2, c)
        # The larger of sin and cos of the angle, by its polynomial too: a
        # square root of 1 - small^2 costs more than the polynomial.
        big = _cos_poly(u2, c)
        p_small = small * small
        p_big = one - p_small
        dp1 = pi * big * small * r * s
        x = z[i]
        if code == 6:  # qlinear: z P0 (z < 0), z P1 (z >= 0), both z * p_big
            a[i] = x * p_big
            d[i] = p_big + abs(x) * dp1
        else:
            p1 = p_big if x >= 0 else p_small
            if code == 4:  # qsigmoid
                a[i] = p1
                d[i] = dp1
            else:  # qrelu
                a[i] = x * p1
                d[i] = p1 + x * dp1


#: Samples per block: every compiled loop runs over a block of samples (long
#: enough to vectorise and amortise its set-up), and a block's hidden
#: activations and slopes, ``2 * n_hidden * ROWS`` values, stay in cache.
ROWS = 1024

# Sums over the samples of a block may be reassociated so that they
# vectorise; everything else keeps its order.
_REDUCE = dict(_OPTIONS, fastmath={"nsz", "contract", "reassoc"})


@njit(**_REDUCE)
def _sum(a, m):
    prefer_vector_width()
    acc = a[0] - a[0]
    for i in range(m):
        acc += a[i]
    return acc


@njit(**_REDUCE)
def _dot(a, b, m):
    prefer_vector_width()
    acc = a[0] - a[0]
    for i in range(m):
        acc += a[i] * b[i]
    return acc


@njit(**_REDUCE)
def _backward_two(delta, d, a, do0, do1, w0, w1, m):
    """The hidden deltas of a unit with two outputs, in one pass.

    Writes ``delta = (w0 do0 + w1 do1) d`` and returns its sum and the two
    output weights' gradients ``sum a do0`` and ``sum a do1``.
    """
    prefer_vector_width()
    zero = w0 - w0
    g_b, g_0, g_1 = zero, zero, zero
    for i in range(m):
        x = (w0 * do0[i] + w1 * do1[i]) * d[i]
        delta[i] = x
        g_b += x
        g_0 += a[i] * do0[i]
        g_1 += a[i] * do1[i]
    return g_b, g_0, g_1


@njit(**_REDUCE)
def _backward_one(delta, d, a, do0, w0, m):
    """As :func:`_backward_two`, for a single output."""
    prefer_vector_width()
    zero = w0 - w0
    g_b, g_0 = zero, zero
    for i in range(m):
        x = w0 * do0[i] * d[i]
        delta[i] = x
        g_b += x
        g_0 += a[i] * do0[i]
    return g_b, g_0


@njit(inline="always", **_OPTIONS)
def _forward_block(
    Zt, p, s0, m, b1, W2, b2, hidden_code, output_code,
    A, D, Zo, Ao, Do, c, bias, bits,
):  # fmt: skip
    """Member ``p``'s hidden and output activations and slopes for samples
    ``s0 : s0 + m`` (into ``A``, ``D``, ``Ao``, ``Do``); adds the hidden
    biases to ``Zt`` while its block is in cache."""
    _, H, K = W2.shape
    for k in range(K):
        bk = b2[p, k]
        zo = Zo[k]
        for i in range(m):
            zo[i] = bk
    for h in range(H):
        z, a, bh = Zt[p * H + h, s0 : s0 + m], A[h], b1[p, h]
        for i in range(m):
            z[i] += bh
        activate(
            hidden_code, z, a[:m], D[h, :m],
            c, bias, bits,
        )  # fmt: skip
        if K == 2:  # the study's (mass, inertia): one pass over a
            w0, w1, zo0, zo1 = W2[p, h, 0], W2[p, h, 1], Zo[0], Zo[1]
            for i in range(m):
                zo0[i] += w0 * a[i]
                zo1[i] += w1 * a[i]
            continue
        for k in range(K):
            wk = W2[p, h, k]
            zo = Zo[k]
            for i in range(m):
                zo[i] += wk * a[i]
    for k in range(K):
        activate(
            output_code, Zo[k, :m], Ao[k, :m], Do[k, :m],
            c, bias, bits,
        )  # fmt: skip


@njit(**_OPTIONS)
def row_pass(
    Zt,
    Yt,
    w,
    b1,
    W2,
    b2,
    hidden_code,
    output_code,
    scale,
    gW2,
    gb1,
    gb2,
    sq,
    A,
    D,
    Zo,
    Ao,
    Do,
    c,
    bias,
    bits,
):
    """Everything between the two wide products, a member and a block at a time.

    ``Zt`` (P * H, n_samples) holds the hidden pre-activations less their
    biases ``b1`` (P, H) on entry (row ``p * H + h`` is unit ``h`` of member
    ``p``) and the hidden deltas on exit. ``Yt`` is (K, n_samples), ``W2``
    (P, H, K), ``b2`` (P, K).
    Accumulates into ``gW2`` (P, H, K), ``gb1`` (P, H), ``gb2`` (P, K) and the
    weighted squared residuals ``sq`` (P, K). ``w`` holds the sample weights,
    ``scale`` is ``1 / (sum(w) * K)``. Every loop runs over the samples of a
    block, contiguous in memory; the weights are scalars.
    """
    prefer_vector_width()
    estimate_reciprocals()
    mxcsr = flush_subnormals()
    n_samples = Zt.shape[1]
    P, H, K = W2.shape
    step = A.shape[1]
    for p in range(P):
        for s0 in range(0, n_samples, step):
            m = min(step, n_samples - s0)
            _forward_block(
                Zt, p, s0, m, b1, W2, b2, hidden_code, output_code,
                A, D, Zo, Ao, Do, c, bias, bits,
            )  # fmt: skip
            for k in range(K):
                ao, do, y = Ao[k], Do[k], Yt[k, s0 : s0 + m]
                for i in range(m):
                    res = ao[i] - y[i]
                    wi = w[s0 + i]
                    ao[i] = wi * res * res  # reused for the squared residual
                    do[i] = res * do[i] * (wi * scale)  # the output delta
                sq[p, k] += _sum(ao, m)
                gb2[p, k] += _sum(do, m)
            for h in range(H):
                delta = Zt[p * H + h, s0 : s0 + m]
                # One or two outputs (the usual cases): one fused pass.
                if K == 2:
                    g_b, g_0, g_1 = _backward_two(
                        delta, D[h], A[h], Do[0], Do[1], W2[p, h, 0], W2[p, h, 1], m
                    )
                    gb1[p, h] += g_b
                    gW2[p, h, 0] += g_0
                    gW2[p, h, 1] += g_1
                    continue
                if K == 1:
                    g_b, g_0 = _backward_one(delta, D[h], A[h], Do[0], W2[p, h, 0], m)
                    gb1[p, h] += g_b
                    gW2[p, h, 0] += g_0
                    continue
                w0, do = W2[p, h, 0], Do[0]
                for i in range(m):
                    delta[i] = w0 * do[i]
                for k in range(1, K):
                    wk, do = W2[p, h, k], Do[k]
                    for i in range(m):
                        delta[i] += wk * do[i]
                d = D[h]
                for i in range(m):
                    delta[i] *= d[i]
                gb1[p, h] += _sum(delta, m)
                a = A[h]
                for k in range(K):
                    gW2[p, h, k] += _dot(a, Do[k], m)
    restore_subnormals(mxcsr)


@njit(**_OPTIONS)
def predict_pass(
    Zt,
    b1,
    W2,
    b2,
    hidden_code,
    output_code,
    out,
    A,
    D,
    Zo,
    Ao,
    Do,
    c,
    bias,
    bits,
):
    """Forward only: ``out`` (P, K, n_samples) from ``Zt`` as in :func:`row_pass`."""
    prefer_vector_width()
    estimate_reciprocals()
    mxcsr = flush_subnormals()
    n_samples = Zt.shape[1]
    P, H, K = W2.shape
    step = A.shape[1]
    for p in range(P):
        for s0 in range(0, n_samples, step):
            m = min(step, n_samples - s0)
            _forward_block(
                Zt, p, s0, m, b1, W2, b2, hidden_code, output_code,
                A, D, Zo, Ao, Do, c, bias, bits,
            )  # fmt: skip
            for k in range(K):
                ao, o = Ao[k], out[p, k, s0 : s0 + m]
                for i in range(m):
                    o[i] = ao[i]
    restore_subnormals(mxcsr)


# --------------------------------------------------------------------------- #
# Population layout and the full pass
# --------------------------------------------------------------------------- #


def supports(network):
    """Whether the fused kernels handle ``network``: one hidden layer, named
    activations of the package's table."""
    return len(network.layer_sizes) == 3 and all(
        act.name in CODES for act in network.activations
    )


def to_layout(coefs_list, intercepts_list):
    """Stack ``P`` networks' parameters in the fused layout.

    Returns ``(W1 (P, H, F), b1 (P, H), W2 (P, H, K), b2 (P, K))``: member
    major, and each member's first layer transposed, so that the hidden
    pre-activations of all members are one ``(P * H, n_samples)`` product.
    """
    return (
        np.stack([np.ascontiguousarray(c[0].T) for c in coefs_list]),
        np.stack([b[0] for b in intercepts_list]),
        np.stack([c[1] for c in coefs_list]),
        np.stack([b[1] for b in intercepts_list]),
    )


def member(layout, p):
    """Member ``p``'s ``(coefs, intercepts)``, as copies in the plain layout."""
    W1, b1, W2, b2 = layout
    return [np.ascontiguousarray(W1[p].T), W2[p].copy()], [b1[p].copy(), b2[p].copy()]


def single_layout(coefs, intercepts):
    """One network's parameters as a population of one, without copying."""
    return coefs[0].T[None], intercepts[0][None], coefs[1][None], intercepts[1][None]


def squared_errors_and_gradients(
    layout, X, Y, w, codes, scratch, block=None, w_sum=None
):
    """Weighted squared residual sums and the unpenalised gradients of all members.

    Parameters
    ----------
    layout : tuple
        ``(W1, b1, W2, b2)`` in the population layout (see :func:`to_layout`).
    X, Y : ndarrays of shape (n_samples, F) and (n_samples, K)
    w : ndarray of shape (n_samples,)
        Sample weights.
    codes : (int, int)
        Hidden and output activation codes.
    scratch : Scratch
    block : int, default=None
        Samples per wide product, so that memory holds ``block * H * P``
        values (None: :data:`._network.SAMPLE_BLOCK`).
    w_sum : float, default=None
        ``w.sum()``, when the caller has it already (every epoch of a fit
        trains on the same weights).

    Returns
    -------
    sq : ndarray of shape (P, K)
        ``sum_i w_i (yhat_ik - y_ik)^2``.
    gW1, gb1, gW2, gb2 : ndarrays in the layout's shapes
        The gradient of ``1/2 mean_k [sq_k / sum(w)]``.
    """
    W1, b1, W2, b2 = layout
    P, H, K = W2.shape
    F = W1.shape[2]
    dtype = X.dtype
    block = _network.SAMPLE_BLOCK if block is None else block
    w_sum = w.sum() if w_sum is None else w_sum
    scale = dtype.type(1.0 / (w_sum * K))
    sq = np.zeros((P, K), dtype)
    gW1 = np.zeros((P * H, F), dtype)
    gb1 = np.zeros((P, H), dtype)
    gW2 = np.zeros((P, H, K), dtype)
    gb2 = np.zeros((P, K), dtype)
    W1_rows = W1.reshape(P * H, F)
    for i in range(0, X.shape[0], block):
        Xb = X[i : i + block]
        Zt = W1_rows @ Xb.T
        row_pass(
            Zt,
            np.ascontiguousarray(Y[i : i + block].T),
            w[i : i + block],
            b1,
            W2,
            b2,
            codes[0],
            codes[1],
            scale,
            gW2,
            gb1,
            gb2,
            sq,
            *scratch.buffers(),
        )
        gW1 += Zt @ Xb
    return sq, gW1.reshape(P, H, F), gb1, gW2, gb2


def population_predict(layout, X, codes, scratch, block=None):
    """Outputs of all members: shape ``(P, n_samples, K)``."""
    W1, b1, W2, b2 = layout
    P, H, K = W2.shape
    block = _network.SAMPLE_BLOCK if block is None else block
    out = np.empty((P, K, X.shape[0]), X.dtype)
    W1_rows = W1.reshape(P * H, W1.shape[2])
    for i in range(0, X.shape[0], block):
        Zt = W1_rows @ X[i : i + block].T
        predict_pass(
            Zt,
            b1,
            W2,
            b2,
            codes[0],
            codes[1],
            out[:, :, i : i + block],
            *scratch.buffers(),
        )
    return out.transpose(0, 2, 1)


class SingleNetworkKernel:
    """The fused kernels behind the plain kernels' interface, for one network.

    :meth:`loss_and_gradients` takes and returns what
    :func:`._network.loss_and_gradients` does, so every solver can use it.
    """

    def __init__(self, network, dtype):
        self.codes = tuple(CODES[act.name] for act in network.activations)
        _, n_hidden, n_outputs = network.layer_sizes
        self.scratch = Scratch(n_hidden, n_outputs, dtype)
        self._ones = np.empty(0, dtype)

    def _weights(self, sample_weight, n_samples, dtype):
        if sample_weight is not None:
            return sample_weight
        if self._ones.shape[0] != n_samples or self._ones.dtype != dtype:
            self._ones = np.ones(n_samples, dtype)
        return self._ones

    def loss_and_gradients(
        self, network, coefs, intercepts, X, Y, *, sample_weight=None, alpha=0.0
    ):
        w = self._weights(sample_weight, X.shape[0], X.dtype)
        w_sum = w.sum()
        sq, gW1, gb1, gW2, gb2 = squared_errors_and_gradients(
            single_layout(coefs, intercepts),
            X,
            Y,
            w,
            self.codes,
            self.scratch,
            w_sum=w_sum,
        )
        mse = sq[0] / w_sum
        loss = 0.5 * mse.mean()
        coef_grads = [np.ascontiguousarray(gW1[0].T), gW2[0]]
        if alpha:
            penalty = sum((W * W).sum() for W in coefs)
            loss = loss + 0.5 * alpha * penalty / w_sum
            for g, W in zip(coef_grads, coefs):
                g += (alpha / w_sum) * W
        return loss, coef_grads, [gb1[0], gb2[0]], np.sqrt(mse)

    def predict(self, coefs, intercepts, X):
        layout = single_layout(coefs, intercepts)
        return np.ascontiguousarray(
            population_predict(layout, X, self.codes, self.scratch)[0]
        )
