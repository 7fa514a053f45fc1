"""The networks' defaults are as accurate as MLPRegressor's (issue 7).

The figure is ``benchmarks/bench_accuracy.py``'s: the validation RMSE of each
target, best of 3 seeds, as a ratio to MLPRegressor's at its own defaults
(``solver="lbfgs", max_iter=5000``, the same wrapper, the same fixed split);
the threshold is 1.0. One triple's ratio is a draw from L-BFGS's chaotic
path over 5000 iterations, which the rounding of the machine's vector
width and BLAS kernels decides: the QANN's robot inertia ratio at seeds 0-2
was 0.794 on a Xeon with AVX-512 and 1.025 on an AMD EPYC with AVX2 (0.76 to
1.03 over five triples there). So the test takes the median over five
disjoint triples (seeds 0-14, ``bench_accuracy.triple_ratios``), which
moves much less between machines than any one triple.
"""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

_PATH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_accuracy.py"
_spec = importlib.util.spec_from_file_location("bench_accuracy", _PATH)
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)

N_TRIPLES = 5

# On load_diabetes (331 noisy training rows) every network overfits: the
# validation RMSE of MLPRegressor's default fit is above the target's standard
# deviation. The QANN overfits more (median 1.27x over five triples, each
# 1.19-1.31x): its smooth Q-ReLU units keep fitting the noise for all 5000
# L-BFGS iterations, its validation error is above MLPRegressor's at every
# iteration budget from 1000 up and every alpha up to 0.1, and the alpha >= 1
# that would fix it costs the noise-free robot fit 5-10x (docs/networks.md,
# "Accuracy at the defaults"). Strict: it fails the day the QANN gets there.
_BEHIND = {
    ("diabetes", "QANNRegressor"): pytest.mark.xfail(
        strict=True,
        reason=(
            "issue 7, open: on load_diabetes the QANN's median best-of-3 "
            "validation RMSE is 1.27x MLPRegressor's (it overfits this small "
            "noisy set more; no default found that fixes it without hurting "
            "the robot data, docs/networks.md); strict, so the test fails the "
            "day the ratio reaches 1.0"
        ),
    )
}
# The CANN is level with MLPRegressor on the two small sets: medians 1.03
# (friedman1; triples 0.78-1.27) and 1.00 (diabetes; 0.93-1.11) on the AMD
# EPYC, so which side of 1.0 it lands on is a coin flip. Not strict for that
# reason; test_default_fit_is_level_with_mlpregressor holds it to 1.1.
_LEVEL = {
    pair: pytest.mark.xfail(
        strict=False,
        reason=(
            "issue 7: the CANN's median ratio on this set is within seed noise "
            "of 1.0 (1.03 on friedman1, 1.00 on diabetes over five triples), "
            "so not strict; test_default_fit_is_level_with_mlpregressor holds "
            "it to 1.1"
        ),
    )
    for pair in (("friedman1", "CANNRegressor"), ("diabetes", "CANNRegressor"))
}


@pytest.fixture(scope="module", params=["robot", "friedman1", "diabetes"])
def ratios(request):
    return request.param, bench.triple_ratios(request.param, N_TRIPLES, n_jobs=-1)


def _median(ratios, network):
    dataset, table = ratios
    ratio = table[network]
    assert ratio.shape == (N_TRIPLES, 2 if dataset == "robot" else 1)
    np.testing.assert_array_equal(table["MLPRegressor"], 1.0)
    return dataset, np.median(ratio, axis=0)


@pytest.mark.parametrize("network", ["CANNRegressor", "QANNRegressor"])
def test_default_fit_is_as_accurate_as_mlpregressor(ratios, network, request):
    dataset, median = _median(ratios, network)
    for marks in (_BEHIND, _LEVEL):
        if (dataset, network) in marks:
            request.applymarker(marks[dataset, network])
    assert np.all(median <= 1.0), f"{network} on {dataset}: {median.round(3)}"


@pytest.mark.parametrize("network", ["CANNRegressor", "QANNRegressor"])
def test_default_fit_is_level_with_mlpregressor(ratios, network, request):
    # Within 10 % wherever the QANN is not known to be behind.
    dataset, median = _median(ratios, network)
    if (dataset, network) in _BEHIND:
        request.applymarker(_BEHIND[dataset, network])
    assert np.all(median <= 1.1), f"{network} on {dataset}: {median.round(3)}"


def test_triple_ratios_are_compare_per_triple(monkeypatch):
    # The median's rows are compare()'s figure on each triple of seeds. Which
    # rows are fitted is not what this checks: the first 90 training and 30
    # validation rows of diabetes, where MLPRegressor's 5000 iterations (its
    # parameters are not ``params``) cost a fifth of the whole split's.
    load = bench.load
    head = tuple(part[:n] for part, n in zip(load("diabetes"), (90, 90, 30, 30)))
    monkeypatch.setattr(
        bench, "load", lambda name: head if name == "diabetes" else load(name)
    )
    table = bench.triple_ratios("diabetes", 2, n_jobs=-1, params={"max_iter": 20})
    for k in range(2):
        seeds = (3 * k, 3 * k + 1, 3 * k + 2)
        one = bench.compare("diabetes", seeds=seeds, n_jobs=-1, params={"max_iter": 20})
        base = one["MLPRegressor"][0]
        for name in bench.ESTIMATORS:
            np.testing.assert_allclose(table[name][k], one[name][0] / base)
