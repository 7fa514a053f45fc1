"""The fused kernels' preferred vector width (SKLEARN_QANN_VECTOR_BITS)."""

import os
import subprocess
import sys
import textwrap
import warnings

import llvmlite.binding as llvm
import numpy as np
import pytest
from numba import njit

from sklearn_qann import QANNRegressor
from sklearn_qann.networks import _vector_width
from sklearn_qann.networks._vector_width import prefer_vector_width, vector_bits


def test_the_default_width_is_512_bits():
    assert vector_bits({}) == 512
    assert _vector_width.VECTOR_BITS == vector_bits()


@pytest.mark.parametrize("value", ["128", "256", " 512 "])
def test_the_width_is_read_from_the_environment(value):
    assert vector_bits({"SKLEARN_QANN_VECTOR_BITS": value}) == int(value)


@pytest.mark.parametrize("bad", ["1024", "wide", ""])
def test_a_bad_width_is_named(bad):
    with pytest.raises(ValueError, match=r"SKLEARN_QANN_VECTOR_BITS must be one of"):
        vector_bits({"SKLEARN_QANN_VECTOR_BITS": bad})


@njit(cache=False, fastmath={"contract"})
def _scaled_sum(a, b, out):
    prefer_vector_width()
    for i in range(a.shape[0]):
        out[i] = a[i] * b[i] + a[i]


def test_the_attribute_reaches_the_compiled_function():
    a = np.linspace(0.0, 1.0, 64)
    out = np.empty_like(a)
    _scaled_sum(a, a, out)
    np.testing.assert_allclose(out, a * a + a)
    (ir,) = _scaled_sum.inspect_llvm().values()
    assert f'"prefer-vector-width"="{_vector_width.VECTOR_BITS}"' in ir
    (asm,) = _scaled_sum.inspect_asm().values()
    host = llvm.get_host_cpu_features().flatten().split(",")
    if _vector_width.VECTOR_BITS == 512 and "+avx512f" in host:
        assert "zmm" in asm  # 512-bit registers: LLVM's own default is 256


def test_a_256_bit_process_gives_the_same_fits(tmp_path):
    """Fits compiled 256 bits wide (their own numba cache) equal this process's."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 5))
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]])
    np.save(tmp_path / "X.npy", X)
    np.save(tmp_path / "Y.npy", Y)
    params = dict(max_iter=60, tol=0.0, random_state=0)
    script = textwrap.dedent(
        f"""
        import sys
        import warnings
        import numpy as np
        from sklearn_qann import QANNRegressor
        from sklearn_qann.networks import _vector_width
        assert _vector_width.VECTOR_BITS == 256
        warnings.simplefilter("ignore")
        X, Y = np.load({str(tmp_path / "X.npy")!r}), np.load({str(tmp_path / "Y.npy")!r})
        dtype = None if sys.argv[1] == "None" else sys.argv[1]
        net = QANNRegressor(dtype=dtype, **{params!r}).fit(X, Y)
        np.save({str(tmp_path)!r} + f"/pred_{{dtype}}.npy", net.predict(X))
        """
    )
    # One process per dtype, side by side: compiling each dtype's kernels
    # anew is nearly all of this test's time.
    processes = {
        dtype: subprocess.Popen(
            [sys.executable, "-c", script, str(dtype)],
            env=dict(
                os.environ,
                SKLEARN_QANN_VECTOR_BITS="256",
                NUMBA_CACHE_DIR=str(tmp_path / f"numba-cache-{dtype}"),
            ),
        )
        for dtype in (None, "float32")
    }
    try:
        for process in processes.values():
            if process.wait() != 0:
                raise subprocess.CalledProcessError(process.returncode, process.args)
    finally:
        for process in processes.values():
            if process.poll() is None:
                process.kill()
                process.wait()
    for dtype, rtol in ((None, 1e-9), ("float32", 1e-4)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            here = QANNRegressor(dtype=dtype, **params).fit(X, Y).predict(X)
        narrow = np.load(tmp_path / f"pred_{dtype}.npy")
        scale = np.abs(here).max()
        np.testing.assert_allclose(narrow, here, rtol=0, atol=rtol * scale)
