"""Fused numba kernels for networks of one hidden layer, one or many at once.

The plain kernels of :mod:`._network` make a NumPy temporary for every step of
every activation: on the paper's 20-20-2 network the memory traffic of those
temporaries and NumPy's scalar ``exp`` cost more than the arithmetic. Here one
compiled pass per sample row computes the hidden activations and their
derivatives, the output layer, the residual and the backward pass through
both activations while the row is in cache; the two wide products (``X @
W1`` and ``X.T @ delta``) stay with BLAS.

A *population* of ``P`` networks of the same architecture, trained on the
same ``X``, is laid out so that the compiled loops run over the members: the
hidden layer's columns are ordered hidden unit major, member minor (column
``h * P + p`` is unit ``h`` of member ``p``), so the first layer of all
members is one ``(n_samples, n_hidden * P)`` product and every loop of the
row pass is contiguous over ``p``. ``P = 1`` is a single network.

The transcendentals are polynomials that the compiler vectorises:
``exp(-|z|)`` by Cody-Waite range reduction and a degree-13 Taylor
polynomial whose power of two is assembled from its exponent bits, and the
qubit's ``sin`` by the degree-15 Taylor polynomial of
:mod:`._activations`. In float64 both are within a few ulp of NumPy's, so the
results equal the plain kernels' to rounding; in float32 they are within a
few float32 ulp. Every kernel is compiled for float64 and float32 on first
use and cached on disk.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import _network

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

# Contraction to FMA and no signed zeros only: no reassociation, so sums keep
# the plain kernels' order up to the FMA rounding. error_model="numpy" drops
# the zero-division checks that would stop the loops from vectorising.
_OPTIONS = dict(
    fastmath={"nsz", "contract"}, error_model="numpy", nogil=True, cache=True
)

# Layout of the constants vector: every constant is read from it, so that one
# source compiles to float32 code for float32 arrays (a Python float literal
# would promote the loops to float64).
_LOG2E, _LN2_HI, _LN2_LO, _EXP_FLOOR, _PI, _HALF_PI, _HALF = range(7)
_EXP0 = 7  # 14 Taylor coefficients of exp: 1/k!, k = 0..13
_SIN0 = _EXP0 + 14  # 8 Taylor coefficients of sin: (-1)^k/(2k+1)!
_COS0 = _SIN0 + 8  # 9 Taylor coefficients of cos: (-1)^k/(2k)!


def kernel_constants(dtype):
    """``(constants, int dtype, exponent bias, mantissa bits)`` for ``dtype``."""
    dtype = np.dtype(dtype)
    if dtype == np.float64:
        # Cody & Waite's split of ln 2: hi has trailing zero bits, so n * hi
        # is exact for the exponents that occur.
        ln2_hi, ln2_lo = 6.93147180369123816490e-01, 1.90821492927058770002e-10
        floor, itype, bias, bits = -708.0, np.int64, 1023, 52
    elif dtype == np.float32:
        ln2_hi, ln2_lo = 0.693145751953125, 1.428606765330187e-06
        floor, itype, bias, bits = -87.0, np.int32, 127, 23
    else:
        raise TypeError(
            f"The fused kernels compute in float32 or float64, not {dtype}."
        )
    values = [1 / math.log(2), ln2_hi, ln2_lo, floor, math.pi, math.pi / 2, 0.5]
    values += [1 / math.factorial(k) for k in range(14)]
    values += [(-1) ** k / math.factorial(2 * k + 1) for k in range(8)]
    values += [(-1) ** k / math.factorial(2 * k) for k in range(9)]
    return np.array(values, dtype=dtype), itype, bias, bits


class Scratch:
    """Buffers of one block of rows for ``n_members`` networks, made once per fit."""

    def __init__(self, n_hidden, n_outputs, n_members, dtype):
        self.constants, itype, self.bias, self.bits = kernel_constants(dtype)
        rows = block_rows(n_hidden * n_members)
        width = rows * n_hidden * n_members
        out_width = rows * n_outputs * n_members
        self.a_h, self.d_h = np.empty(width, dtype), np.empty(width, dtype)
        self.z_o = np.empty(out_width, dtype)
        self.a_o, self.d_o = np.empty(out_width, dtype), np.empty(out_width, dtype)
        self.ints = np.empty(max(width, out_width), itype)
        # The same memory read as floats: the powers of two built bit by bit.
        self.powers = self.ints.view(dtype)

    def buffers(self):
        return (
            self.a_h,
            self.d_h,
            self.z_o,
            self.a_o,
            self.d_o,
            self.ints,
            self.powers,
            self.constants,
            self.bias,
            self.bits,
        )


@njit(inline="always", **_OPTIONS)
def _exp_neg_abs(z, out, ints, powers, c, bias, bits):
    """``out = exp(-|z|)`` (flushed to the smallest normal number below the floor)."""
    log2e, hi, lo, floor, half = (
        c[_LOG2E],
        c[_LN2_HI],
        c[_LN2_LO],
        c[_EXP_FLOOR],
        c[_HALF],
    )
    e0, e1, e2, e3 = c[_EXP0], c[_EXP0 + 1], c[_EXP0 + 2], c[_EXP0 + 3]
    e4, e5, e6, e7 = c[_EXP0 + 4], c[_EXP0 + 5], c[_EXP0 + 6], c[_EXP0 + 7]
    e8, e9, e10, e11 = c[_EXP0 + 8], c[_EXP0 + 9], c[_EXP0 + 10], c[_EXP0 + 11]
    e12, e13 = c[_EXP0 + 12], c[_EXP0 + 13]
    n = z.shape[0]
    for i in range(n):
        x = max(-abs(z[i]), floor)
        k = np.trunc(x * log2e - half)  # x <= 0: truncating (t - 1/2) rounds t
        r = (x - k * hi) - k * lo  # |r| <= ln(2) / 2
        p = e12 + r * e13
        p = e11 + r * p
        p = e10 + r * p
        p = e9 + r * p
        p = e8 + r * p
        p = e7 + r * p
        p = e6 + r * p
        p = e5 + r * p
        p = e4 + r * p
        p = e3 + r * p
        p = e2 + r * p
        p = e1 + r * p
        out[i] = e0 + r * p
        ints[i] = (int(k) + bias) << bits  # the bits of 2^k
    for i in range(n):
        out[i] *= powers[i]


@njit(inline="always", **_OPTIONS)
def activate(code, z, a, d, ints, powers, c, bias, bits):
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
    _exp_neg_abs(z, a, ints, powers, c, bias, bits)  # a = exp(-|z|)
    if code == 2:  # logistic: sigmoid(|z|) = 1 / (1 + e), sigmoid(-|z|) = e / (1 + e)
        for i in range(n):
            e = a[i]
            r = one / (one + e)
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
    s1, s2, s3, s4 = c[_SIN0 + 1], c[_SIN0 + 2], c[_SIN0 + 3], c[_SIN0 + 4]
    s5, s6, s7 = c[_SIN0 + 5], c[_SIN0 + 6], c[_SIN0 + 7]
    c1, c2, c3, c4 = c[_COS0 + 1], c[_COS0 + 2], c[_COS0 + 3], c[_COS0 + 4]
    c5, c6, c7, c8 = c[_COS0 + 5], c[_COS0 + 6], c[_COS0 + 7], c[_COS0 + 8]
    for i in range(n):
        # The qubit angle's smaller sine, as in _activations._half_angle_terms.
        e = a[i]
        r = one / (one + e)  # sigmoid(|z|)
        s = e * r  # sigmoid(-|z|)
        u = s * half_pi  # in (0, pi/4]
        u2 = u * u
        q = s6 + u2 * s7
        q = s5 + u2 * q
        q = s4 + u2 * q
        q = s3 + u2 * q
        q = s2 + u2 * q
        q = s1 + u2 * q
        small = u + u * (u2 * q)
        # The larger of sin and cos of the angle, by its polynomial too: a
        # square root of 1 - small^2 costs more than eight FMAs.
        q = c7 + u2 * c8
        q = c6 + u2 * q
        q = c5 + u2 * q
        q = c4 + u2 * q
        q = c3 + u2 * q
        q = c2 + u2 * q
        q = c1 + u2 * q
        big = one + u2 * q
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


#: Elements of hidden activations per block of rows: each compiled loop runs
#: over a block of rows at once (long loops vectorise and amortise their
#: set-up), and a block's activations and slopes stay in the L1/L2 cache.
BLOCK_ELEMENTS = 4096


#: From this many members on, the loops run over the members (vectorised);
#: below it, over the hidden units.
_WIDE = 4


def block_rows(width):
    """Rows per block for a hidden layer of ``width`` columns (``H * P``)."""
    return max(1, BLOCK_ELEMENTS // width)


@njit(**_OPTIONS)
def _output_layer(A, W2, b2, Zo):
    """``Zo[r, k, p] = b2[k, p] + sum_h A[r, h, p] W2[h, k, p]`` for a block.

    Every index is a loop variable: numba then knows it is not negative and
    drops the wrap-around test that would stop the loops from vectorising.
    """
    H, K, P = W2.shape
    if P < _WIDE:
        # Few members: a dot product per output beats loops of length P.
        for r in range(A.shape[0]):
            for k in range(K):
                for p in range(P):
                    acc = b2[k, p]
                    for h in range(H):
                        acc += A[r, h, p] * W2[h, k, p]
                    Zo[r, k, p] = acc
        return
    for r in range(A.shape[0]):
        for k in range(K):
            for p in range(P):
                Zo[r, k, p] = b2[k, p]
        for h in range(H):
            for k in range(K):
                for p in range(P):
                    Zo[r, k, p] += A[r, h, p] * W2[h, k, p]


@njit(inline="always", **_OPTIONS)
def _forward_block(
    block, rows, W2, b2, hidden_code, output_code,
    a_h, d_h, z_o, a_o, d_o, ints, powers, c, bias, bits,
):  # fmt: skip
    """Hidden activations and slopes, then the output layer's, for a block."""
    H, K, P = W2.shape
    activate(hidden_code, block, a_h, d_h, ints, powers, c, bias, bits)
    A = a_h[: rows * H * P].reshape(rows, H, P)
    Zo = z_o[: rows * K * P].reshape(rows, K, P)
    _output_layer(A, W2, b2, Zo)
    activate(output_code, z_o[: rows * K * P], a_o, d_o, ints, powers, c, bias, bits)


@njit(**_OPTIONS)
def row_pass(
    Z,
    Y,
    w,
    W2,
    b2,
    hidden_code,
    output_code,
    scale,
    gW2,
    gb1,
    gb2,
    sq,
    a_h,
    d_h,
    z_o,
    a_o,
    d_o,
    ints,
    powers,
    c,
    bias,
    bits,
):
    """Everything between the two wide products, a block of rows at a time.

    ``Z`` (n_samples, H * P) holds the hidden pre-activations on entry and the
    hidden deltas on exit. ``W2`` is (H, K, P), ``b2`` (K, P). Accumulates
    into ``gW2`` (H, K, P), ``gb1`` (H, P), ``gb2`` (K, P) and the weighted
    squared residuals ``sq`` (K, P). ``w`` holds the sample weights, ``scale``
    is ``1 / (sum(w) * K)``. The scratch vectors hold a block of rows.
    """
    n_samples = Z.shape[0]
    H, K, P = W2.shape
    width, out_width = H * P, K * P
    step = max(1, a_h.shape[0] // width)
    for start in range(0, n_samples, step):
        rows = min(step, n_samples - start)
        block = Z[start : start + rows].reshape(rows * width)
        _forward_block(
            block, rows, W2, b2, hidden_code, output_code,
            a_h, d_h, z_o, a_o, d_o, ints, powers, c, bias, bits,
        )  # fmt: skip
        A = a_h[: rows * width].reshape(rows, H, P)
        D = d_h[: rows * width].reshape(rows, H, P)
        Ao = a_o[: rows * out_width].reshape(rows, K, P)
        Do = d_o[: rows * out_width].reshape(rows, K, P)
        Delta = block.reshape(rows, H, P)
        for r in range(rows):
            wn = w[start + r]
            sw = wn * scale
            for k in range(K):
                yk = Y[start + r, k]
                for p in range(P):
                    res = Ao[r, k, p] - yk
                    sq[k, p] += wn * res * res
                    delta = res * Do[r, k, p] * sw
                    Do[r, k, p] = delta  # reused as the output delta
                    gb2[k, p] += delta
            if P < _WIDE:
                for p in range(P):
                    for h in range(H):
                        acc = W2[h, 0, p] * Do[r, 0, p]
                        gW2[h, 0, p] += A[r, h, p] * Do[r, 0, p]
                        for k in range(1, K):
                            acc += W2[h, k, p] * Do[r, k, p]
                            gW2[h, k, p] += A[r, h, p] * Do[r, k, p]
                        acc *= D[r, h, p]
                        Delta[r, h, p] = acc
                        gb1[h, p] += acc
                continue
            for h in range(H):
                for k in range(K):
                    for p in range(P):
                        gW2[h, k, p] += A[r, h, p] * Do[r, k, p]
                for p in range(P):
                    Delta[r, h, p] = W2[h, 0, p] * Do[r, 0, p]
                for k in range(1, K):
                    for p in range(P):
                        Delta[r, h, p] += W2[h, k, p] * Do[r, k, p]
                for p in range(P):
                    Delta[r, h, p] *= D[r, h, p]
                    gb1[h, p] += Delta[r, h, p]


@njit(**_OPTIONS)
def predict_pass(
    Z,
    W2,
    b2,
    hidden_code,
    output_code,
    out,
    a_h,
    d_h,
    z_o,
    a_o,
    d_o,
    ints,
    powers,
    c,
    bias,
    bits,
):
    """Forward only: ``out`` (n_samples, K, P) from hidden pre-activations ``Z``."""
    n_samples = Z.shape[0]
    H, K, P = W2.shape
    width, out_width = H * P, K * P
    step = max(1, a_h.shape[0] // width)
    for start in range(0, n_samples, step):
        rows = min(step, n_samples - start)
        block = Z[start : start + rows].reshape(rows * width)
        _forward_block(
            block, rows, W2, b2, hidden_code, output_code,
            a_h, d_h, z_o, a_o, d_o, ints, powers, c, bias, bits,
        )  # fmt: skip
        Ao = a_o[: rows * out_width].reshape(rows, K, P)
        for r in range(rows):
            for k in range(K):
                for p in range(P):
                    out[start + r, k, p] = Ao[r, k, p]


# --------------------------------------------------------------------------- #
# Population layout and the full pass
# --------------------------------------------------------------------------- #


def supports(network):
    """Whether the fused kernels handle ``network``: one hidden layer, named
    activations of the package's table."""
    return len(network.layer_sizes) == 3 and all(
        act.name in CODES for act in network.activations
    )


def pays(network):
    """Whether the fused kernels beat the plain ones for one network: they do
    where an activation needs an exponential (NumPy's relu and identity
    passes are already cheap; ``benchmarks/bench_networks.py``)."""
    return supports(network) and any(
        act.name not in ("relu", "identity") for act in network.activations
    )


def to_layout(coefs_list, intercepts_list):
    """Stack ``P`` networks' parameters in the fused layout.

    Returns ``(W1 (F, H * P), b1 (H, P), W2 (H, K, P), b2 (K, P))``.
    """
    W1 = np.stack([c[0] for c in coefs_list], axis=-1)  # (F, H, P)
    F, H, P = W1.shape
    return (
        np.ascontiguousarray(W1).reshape(F, H * P),
        np.ascontiguousarray(np.stack([b[0] for b in intercepts_list], axis=-1)),
        np.ascontiguousarray(np.stack([c[1] for c in coefs_list], axis=-1)),
        np.ascontiguousarray(np.stack([b[1] for b in intercepts_list], axis=-1)),
    )


def member(layout, p):
    """Member ``p``'s ``(coefs, intercepts)``, as copies in the plain layout."""
    W1, b1, W2, b2 = layout
    H, K, P = W2.shape
    W1p = W1.reshape(W1.shape[0], H, P)[:, :, p].copy()
    return [W1p, W2[:, :, p].copy()], [b1[:, p].copy(), b2[:, p].copy()]


def single_layout(coefs, intercepts):
    """One network's parameters as a population of one, without copying."""
    c = np.ascontiguousarray
    return (
        c(coefs[0]),
        c(intercepts[0])[:, None],
        c(coefs[1])[:, :, None],
        c(intercepts[1])[:, None],
    )


def squared_errors_and_gradients(layout, X, Y, w, codes, scratch, block=None):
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
        Rows per wide product, so that memory holds ``block * H * P`` values
        (None: :data:`._network.SAMPLE_BLOCK`).

    Returns
    -------
    sq : ndarray of shape (K, P)
        ``sum_i w_i (yhat_ik - y_ik)^2``.
    gW1, gb1, gW2, gb2 : ndarrays in the layout's shapes
        The gradient of ``1/2 mean_k [sq_k / sum(w)]``.
    """
    W1, b1, W2, b2 = layout
    H, K, P = W2.shape
    dtype = X.dtype
    block = _network.SAMPLE_BLOCK if block is None else block
    scale = dtype.type(1.0 / (w.sum() * K))
    sq = np.zeros((K, P), dtype)
    gW1 = np.zeros_like(W1)
    gb1 = np.zeros((H, P), dtype)
    gW2 = np.zeros((H, K, P), dtype)
    gb2 = np.zeros((K, P), dtype)
    b1_row = b1.reshape(H * P)
    for i in range(0, X.shape[0], block):
        Xb = X[i : i + block]
        Z = Xb @ W1
        Z += b1_row
        row_pass(
            Z,
            Y[i : i + block],
            w[i : i + block],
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
        gW1 += Xb.T @ Z
    return sq, gW1, gb1, gW2, gb2


def population_predict(layout, X, codes, scratch, block=None):
    """Outputs of all members: shape ``(n_samples, K, P)``."""
    W1, b1, W2, b2 = layout
    H, K, P = W2.shape
    block = _network.SAMPLE_BLOCK if block is None else block
    out = np.empty((X.shape[0], K, P), X.dtype)
    b1_row = b1.reshape(H * P)
    for i in range(0, X.shape[0], block):
        Z = X[i : i + block] @ W1
        Z += b1_row
        predict_pass(
            Z, W2, b2, codes[0], codes[1], out[i : i + block], *scratch.buffers()
        )
    return out


class SingleNetworkKernel:
    """The fused kernels behind the plain kernels' interface, for one network.

    :meth:`loss_and_gradients` takes and returns what
    :func:`._network.loss_and_gradients` does, so every solver can use it.
    """

    def __init__(self, network, dtype):
        self.codes = tuple(CODES[act.name] for act in network.activations)
        _, n_hidden, n_outputs = network.layer_sizes
        self.scratch = Scratch(n_hidden, n_outputs, 1, dtype)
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
        sq, gW1, gb1, gW2, gb2 = squared_errors_and_gradients(
            single_layout(coefs, intercepts), X, Y, w, self.codes, self.scratch
        )
        w_sum = w.sum()
        mse = sq[:, 0] / w_sum
        loss = 0.5 * mse.mean()
        coef_grads = [gW1, gW2[:, :, 0]]
        if alpha:
            penalty = sum((W * W).sum() for W in coefs)
            loss = loss + 0.5 * alpha * penalty / w_sum
            for g, W in zip(coef_grads, coefs):
                g += (alpha / w_sum) * W
        return loss, coef_grads, [gb1[:, 0], gb2[:, 0]], np.sqrt(mse)

    def predict(self, coefs, intercepts, X):
        layout = single_layout(coefs, intercepts)
        return population_predict(layout, X, self.codes, self.scratch)[:, :, 0]
