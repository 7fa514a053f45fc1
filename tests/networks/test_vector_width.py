"""wide_vector_cpu_features and the kernels compiled 512 bits wide."""

import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

from sklearn_qann import QANNRegressor
from sklearn_qann.networks import _vector_width, wide_vector_cpu_features


def test_avx512_features_turn_off_the_256_bit_preference():
    assert (
        wide_vector_cpu_features("+avx2,+avx512f,+prefer-256-bit,+fma")
        == "+avx2,+avx512f,+fma,-prefer-256-bit"
    )
    # the flag is added when LLVM's list does not name it
    assert wide_vector_cpu_features("+avx512f") == "+avx512f,-prefer-256-bit"


@pytest.mark.parametrize("features", ["+avx2,+fma", "+avx2,-avx512f", "+neon"])
def test_features_without_avx512_are_unchanged(features):
    assert wide_vector_cpu_features(features) == features


def test_default_reads_this_cpu(monkeypatch):
    monkeypatch.setattr(_vector_width, "_host_features", lambda: "+sse2,+avx512f")
    assert wide_vector_cpu_features() == "+sse2,+avx512f,-prefer-256-bit"


@pytest.mark.parametrize("bad", ["", 3])
def test_bad_features_are_named(bad):
    with pytest.raises(ValueError, match=r"host_features must be .* got"):
        wide_vector_cpu_features(bad)


def test_wide_kernels_give_the_default_fit(tmp_path):
    """A fit in a process whose numba compiles 512-bit loops equals this one's."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 5))
    Y = np.column_stack([np.sin(X[:, 0]), X[:, 1] * X[:, 2]])
    np.save(tmp_path / "X.npy", X)
    np.save(tmp_path / "Y.npy", Y)
    params = dict(max_iter=60, tol=0.0, random_state=0)
    script = textwrap.dedent(
        f"""
        import warnings
        import numpy as np
        from sklearn_qann import QANNRegressor
        warnings.simplefilter("ignore")
        X, Y = np.load({str(tmp_path / "X.npy")!r}), np.load({str(tmp_path / "Y.npy")!r})
        for dtype in (None, "float32"):
            net = QANNRegressor(dtype=dtype, **{params!r}).fit(X, Y)
            np.save({str(tmp_path)!r} + f"/pred_{{dtype}}.npy", net.predict(X))
        """
    )
    env = dict(os.environ, NUMBA_CPU_FEATURES=wide_vector_cpu_features())
    subprocess.run([sys.executable, "-c", script], env=env, check=True)
    for dtype, rtol in ((None, 1e-9), ("float32", 1e-4)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            here = QANNRegressor(dtype=dtype, **params).fit(X, Y).predict(X)
        wide = np.load(tmp_path / f"pred_{dtype}.npy")
        scale = np.abs(here).max()
        np.testing.assert_allclose(wide, here, rtol=0, atol=rtol * scale)
