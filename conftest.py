"""Test-session set-up shared by tests/ and the doctests in sklearn_qann/."""

import os

# scikit-learn's array-API estimator check needs SciPy's array-API mode, which
# SciPy reads once at import: set it before anything imports SciPy, so that the
# check runs instead of being skipped.
os.environ.setdefault("SCIPY_ARRAY_API", "1")
# Examples and figure tests draw off-screen.
os.environ.setdefault("MPLBACKEND", "Agg")

# Property-based tests explore new examples on developers' machines, but CI
# replays a fixed set so that a landing never depends on the draw.
try:
    from hypothesis import settings
except ImportError:  # hypothesis is in the test extra; doctest-only runs may lack it
    pass
else:
    settings.register_profile("ci", derandomize=True, print_blob=True)
    if os.environ.get("CI"):
        settings.load_profile("ci")


import pytest  # noqa: E402  (after the environment above)


@pytest.fixture
def single_fits_not_as_populations(monkeypatch):
    """Single ``gd`` and ``lbfgs`` fits through the general loops.

    A plain fit on the fused kernels trains as a population of one; tests
    whose reference is the general first-order loop or SciPy's L-BFGS-B
    (``_solvers.run_first_order``, ``_solvers.run_lbfgs``) switch that off.
    """
    from sklearn_qann.networks import _regressors

    monkeypatch.setattr(
        _regressors._BaseQuantumMLP,
        "_trains_alone_as_population",
        lambda self, *args: False,
    )
