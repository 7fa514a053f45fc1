"""Test-session set-up shared by tests/ and the doctests in sklearn_qann/."""

import os

# scikit-learn's array-API estimator check needs SciPy's array-API mode, which
# SciPy reads once at import: set it before anything imports SciPy, so that the
# check runs instead of being skipped.
os.environ.setdefault("SCIPY_ARRAY_API", "1")
# Examples and figure tests draw off-screen.
os.environ.setdefault("MPLBACKEND", "Agg")
