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
