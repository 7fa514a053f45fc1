"""The robustness section's mismatch, its plan and its rows."""

import numpy as np
import pytest

from sklearn_qann.identify import NUISANCE_RANGES
from sklearn_qann.robot import FEATURE_KINDS, RobotParams
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._robustness import (
    MISMATCH,
    PRIORITY,
    draw_mismatch,
    plan_robustness,
)
from sklearn_qann.study._tasks import SearchKey, seed_of
from sklearn_qann.study._trials import draw_parameters


def test_the_mismatch_is_the_identifiers_nuisance_ranges_as_factors():
    # Exactly the factors (and order: the draws') the section always used.
    assert list(MISMATCH.items()) == [
        ("cornering_front", (0.8, 1.2)),
        ("cornering_rear", (0.8, 1.2)),
        ("viscous_surge", (0.7, 1.3)),
        ("viscous_sway", (0.7, 1.3)),
        ("viscous_yaw", (0.7, 1.3)),
    ]
    nominal = RobotParams()
    for name, (low, high) in NUISANCE_RANGES:
        factors = MISMATCH[name]
        assert factors == pytest.approx(
            (low / getattr(nominal, name), high / getattr(nominal, name)), rel=1e-12
        )


def test_draw_mismatch_scales_the_nominal_constants():
    constants = draw_mismatch(500, np.random.default_rng(0))
    assert list(constants) == list(MISMATCH)
    nominal = RobotParams()
    for name, (low, high) in MISMATCH.items():
        factor = constants[name] / getattr(nominal, name)
        assert factor.shape == (500,) and low <= factor.min() < factor.max() <= high
    # Uniform factors, drawn in MISMATCH's order from one stream.
    rng = np.random.default_rng(0)
    first = nominal.cornering_front * rng.uniform(0.8, 1.2, size=500)
    np.testing.assert_array_equal(constants["cornering_front"], first)


def test_plan_robustness_pairs_its_feature_sets():
    s = make_settings(
        "quick", {"robustness_robots": [6, 4], "robustness_trials": 2, "epochs": 7}
    )
    tuned = {SearchKey("standardised", "QANN"): {"alpha": 0.01}}
    tasks = plan_robustness(s, tuned)
    assert [(t.trial, t.data["features"]) for t in tasks] == [
        (j, f) for j in range(2) for f in FEATURE_KINDS
    ]
    assert [t.key for t in tasks[:2]] == [
        "robustness_paper_standardised_QANN+CANN_noise0_trial000",
        "robustness_rich_standardised_QANN+CANN_noise0_trial000",
    ]
    assert [t.priority for t in tasks[:2]] == [PRIORITY["paper"], PRIORITY["rich"]]
    assert tasks[0].params == {"QANN": {"alpha": 0.01}, "CANN": {}}
    assert tasks[0].seed == seed_of(0, "trial", 0) and tasks[0].epochs == 7
    # One trial's feature sets share its robots; trials draw their own.
    paper, rich = tasks[0].data, tasks[1].data
    assert (
        paper["train"] is rich["train"]
        and paper["test_constants"] is rich["test_constants"]
    )
    assert paper["train"].shape == (6, 2) and paper["test"].shape == (4, 2)
    rng = np.random.default_rng(seed_of(0, "robustness", 0))
    np.testing.assert_array_equal(paper["train"], draw_parameters(6, rng))
    assert not np.array_equal(tasks[2].data["train"], paper["train"])
    assert plan_robustness(make_settings("quick", {"robustness_trials": 0}), {}) == []
