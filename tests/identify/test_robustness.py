"""Robust to what the user does not know: randomised tyres and damping.

Test robots draw each cornering stiffness (front and rear apart) in
x[0.8, 1.2] of nominal and each viscous coefficient in x[0.7, 1.3], and are
logged once at 50 Hz with 1 mm noise. The default identifier of
``sklearn-qann train`` randomises the same constants (and the actuators) in
training; the nominal one (conftest) assumes them known: its network alone
is confidently wrong, and its refinement's model check flags the robots.
"""

import numpy as np
import pytest

from sklearn_qann.identify import RobotConfig, RobotIdentifier, load_identifier
from sklearn_qann.identify._config import (
    ACTUATOR_RANGES,
    NOMINAL_RANGES,
    NUISANCE_RANGES,
)
from sklearn_qann.robot import RobotParams, log_from_simulation, simulate

THRESHOLDS = {"mass": 0.05, "inertia": 0.005}  # kg, kg m^2


def _mismatched_robots(n, seed, noise_std):
    rng = np.random.default_rng(seed)
    nominal = RobotParams()
    truth = {name: rng.uniform(low, high, n) for name, (low, high) in NOMINAL_RANGES}
    constants = {}
    for name, _ in NUISANCE_RANGES:
        spread = 0.2 if name.startswith("cornering") else 0.3
        constants[name] = getattr(nominal, name) * rng.uniform(
            1 - spread, 1 + spread, n
        )
    run = simulate(
        truth["mass"],
        truth["inertia"],
        constants=constants,
        noise_std=noise_std,
        random_state=seed,
    )
    return {**truth, **constants}, run


@pytest.fixture(scope="module")
def mismatched():
    return _mismatched_robots(100, 2026, 0.001)


def _evaluate(identify_each, identifier, robots, run, refine=True):
    logs = [
        log_from_simulation(run, i, sample_rate=50.0)
        for i in range(len(robots["mass"]))
    ]
    truth = np.column_stack([robots[t] for t in identifier.targets_])
    results = identify_each(identifier, logs, refine=refine)
    pred = np.array([r.estimate for r in results])
    intervals = np.array([r.interval for r in results])
    flagged = np.mean([r.fit == "misfit" for r in results])
    rmse = np.sqrt(np.mean((pred - truth) ** 2, axis=0))
    covered = np.mean(
        (intervals[..., 0] <= truth) & (truth <= intervals[..., 1]), axis=0
    )
    return (
        dict(zip(identifier.targets_, rmse)),
        dict(zip(identifier.targets_, covered)),
        flagged,
    )


def test_randomised_training_identifies_mismatched_robots(
    default_identifier_file, mismatched, identify_each
):
    identifier = load_identifier(default_identifier_file)
    assert identifier.config_.nuisances == tuple(
        n for n, _ in NUISANCE_RANGES + ACTUATOR_RANGES
    )
    network, _, _ = _evaluate(identify_each, identifier, *mismatched, refine=False)
    rmse, covered, flagged = _evaluate(identify_each, identifier, *mismatched)
    for target, limit in THRESHOLDS.items():
        assert network[target] <= 2 * limit, (target, network)
        assert rmse[target] <= limit, (target, rmse)
        assert covered[target] >= 0.85, (target, covered)
    assert rmse["mass"] < 0.5 * network["mass"]
    assert flagged <= 0.05


def test_nominal_training_is_confidently_wrong_on_them_unless_checked(
    default_identifier_file, nominal_identifier_file, mismatched, identify_each
):
    robust, _, _ = _evaluate(
        identify_each, load_identifier(default_identifier_file), *mismatched, False
    )
    nominal = load_identifier(nominal_identifier_file)
    wrong, covered, _ = _evaluate(identify_each, nominal, *mismatched, refine=False)
    assert wrong["inertia"] > 5 * robust["inertia"]
    assert wrong["mass"] > 2 * robust["mass"]
    assert covered["inertia"] < 0.5  # the network's intervals do not know it
    # Refined and checked, the same identifier says the model does not fit.
    _, _, flagged = _evaluate(identify_each, nominal, *mismatched, refine=True)
    assert flagged >= 0.9


def test_a_tyre_is_identified_too(identify_each):
    ranges = NOMINAL_RANGES + NUISANCE_RANGES
    config = RobotConfig(ranges=ranges, targets=("mass", "inertia", "cornering_front"))
    identifier = RobotIdentifier(
        config=config,
        noise_mm=0.0,
        n_robots=4000,
        # No interval is read here: the fewest calibration runs. Each part of
        # the fit has its own seed, so the network and the refinement's check
        # are the ones the default calibration (1000 robots x 10 runs) gives.
        n_calibration=10,
        max_runs=1,
        n_validation=0,
        n_refined=20,
        random_state=0,
    ).fit()
    assert identifier.targets_ == ("mass", "inertia", "cornering_front")
    robots, run = _mismatched_robots(200, 7, 0.0)  # noise-free logs
    rmse, _, _ = _evaluate(identify_each, identifier, robots, run, refine=False)
    assert rmse["cornering_front"] < 0.1 * (120.0 - 80.0), rmse
    # Refined, the noise-free logs give the tyre almost exactly.
    first_ten = {k: v[:10] for k, v in robots.items()}
    rmse, _, _ = _evaluate(identify_each, identifier, first_ten, run)
    assert rmse["cornering_front"] < 0.01 * (120.0 - 80.0), rmse
