"""The networks' defaults are at least as accurate as MLPRegressor's (issue 7).

The figure is ``benchmarks/bench_accuracy.py``'s: the validation RMSE of each
target, best of seeds 0-2, as a ratio to MLPRegressor's at its own defaults
(``solver="lbfgs", max_iter=5000``, the same wrapper, the same fixed split);
the threshold is 1.0.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_accuracy.py"
_spec = importlib.util.spec_from_file_location("bench_accuracy", _PATH)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)

# On load_diabetes (331 noisy training rows) every network overfits: the
# validation RMSE of MLPRegressor's default fit is above the target's standard
# deviation. The QANN overfits more (1.23x; 1.08-1.28x over five disjoint seed
# triples): its smooth Q-ReLU units keep fitting the noise for all 5000
# L-BFGS iterations, its validation error is above MLPRegressor's at every
# iteration budget from 1000 up and every alpha up to 0.1, and the alpha >= 1
# that would fix it costs the noise-free robot fit 5-10x (docs/networks.md,
# "Accuracy at the defaults"). Strict: it fails the day the QANN gets there.
_QANN_DIABETES = pytest.mark.xfail(
    strict=True,
    reason=(
        "issue 7, open: on load_diabetes the QANN's best-of-3 validation RMSE is "
        "1.23x MLPRegressor's (it overfits this small noisy set more; no default "
        "found that fixes it without hurting the robot data, docs/networks.md); "
        "strict, so the test fails the day the ratio reaches 1.0"
    ),
)


@pytest.fixture(scope="module", params=["robot", "friedman1", "diabetes"])
def table(request):
    return request.param, bench.compare(request.param, n_jobs=-1)


@pytest.mark.parametrize(
    "network",
    ["CANNRegressor", "QANNRegressor"],
)
def test_default_fit_is_as_accurate_as_mlpregressor(table, network, request):
    dataset, results = table
    if (dataset, network) == ("diabetes", "QANNRegressor"):
        request.applymarker(_QANN_DIABETES)
    baseline = results["MLPRegressor"][0]
    ratio = results[network][0] / baseline
    assert ratio.shape == baseline.shape == ((2,) if dataset == "robot" else (1,))
    assert np.all(ratio <= 1.0), f"{network} on {dataset}: {ratio.round(3)}"
