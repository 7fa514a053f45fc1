"""Identifiers shared by the identify tests: trained once per session."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from sklearn_qann.identify import (
    RobotConfig,
    RobotIdentifier,
    config_to_toml,
    save_identifier,
)
from sklearn_qann.identify._config import NOMINAL_RANGES
from sklearn_qann.robot import simulate

#: Every constant but mass and inertia known exactly, the paper's features.
NOMINAL = RobotConfig(ranges=NOMINAL_RANGES, features="paper")


@pytest.fixture(scope="session")
def small_identifier():
    """A quick identifier: enough for the interface, not for accuracy."""
    return RobotIdentifier(
        config=NOMINAL,
        n_robots=400,
        n_calibration=100,
        n_validation=50,
        n_refined=100,
        max_runs=5,
        max_iter=300,
        random_state=0,
    ).fit()


@pytest.fixture(scope="session")
def small_identifier_file(small_identifier, tmp_path_factory):
    file = tmp_path_factory.mktemp("identifier") / "small.npz"
    save_identifier(small_identifier, file)
    return file


def _train(folder, name, *options):
    """``sklearn-qann train`` as a user runs it: the file it writes."""
    from sklearn_qann.study import main

    file = folder / f"{name}.npz"
    assert main(["train", "--out", str(file), *map(str, options)]) == 0
    return file


@pytest.fixture(scope="session")
def nominal_identifier_file(tmp_path_factory):
    """The default training of a robot whose other constants are known."""
    folder = tmp_path_factory.mktemp("identifier")
    config = folder / "nominal.toml"
    config.write_text(config_to_toml(NOMINAL))
    return _train(folder, "nominal", "--config", config)


@pytest.fixture(scope="session")
def default_identifier_file(tmp_path_factory):
    """``sklearn-qann train`` with its defaults: tyres and damping unknown."""
    return _train(tmp_path_factory.mktemp("identifier"), "default")


@pytest.fixture(scope="session")
def identify_each():
    """``identify_each(identifier, logs, **options)``: ``identifier.identify(
    logs, **options)`` for logs of different robots, in chunks on joblib's
    workers.

    Without ``same_robot`` every log is identified on its own (its network
    estimate, its refinement, its check), so the results are those of one
    ``identify`` call on all the logs, to the bit; the tests' hundreds of
    refinements then run on all the cores (the trained identifiers' own
    refinements at ``fit`` already do, ``n_jobs=-1``). On one core this is
    the plain call.
    """
    from joblib import Parallel, delayed, effective_n_jobs

    def identify(identifier, logs, **options):
        assert not options.get("same_robot"), "one robot's logs are one fit"
        logs = list(logs)
        chunks = max(1, min(len(logs), 4 * effective_n_jobs(-1)))
        bounds = np.linspace(0, len(logs), chunks + 1).astype(int)
        parts = Parallel(n_jobs=-1)(
            delayed(identifier.identify)(logs[a:b], **options)
            for a, b in zip(bounds[:-1], bounds[1:])
            if b > a
        )
        return [result for part in parts for result in part]

    return identify


@pytest.fixture(scope="session")
def test_robots():
    """200 robots drawn in the default ranges by the tests themselves."""
    rng = np.random.default_rng(20261216)
    mass, inertia = rng.uniform(5, 20, 200), rng.uniform(0.1, 0.25, 200)
    runs = [
        simulate(mass, inertia, noise_std=0.001, random_state=1000 + k)
        for k in range(5)
    ]
    return np.column_stack([mass, inertia]), runs


@pytest.fixture(scope="session")
def coverage_band():
    """The share of ``n_test`` points a split-conformal interval may cover.

    With ``n_calibration`` scores, the coverage given the calibration set is
    Beta(k, n + 1 - k) distributed, k = ceil((n + 1) * confidence) (Vovk
    2012; Angelopoulos & Bates 2021, sec. 3.2), and the count covered among
    ``n_test`` fresh points is beta-binomial. The band holds 99.9 % of it: a
    well-calibrated interval falls outside it once in a thousand draws, and
    one that misses its confidence by a few points does not fall inside.
    """
    from scipy.stats import betabinom

    def band(n_test, n_calibration, confidence=0.9, level=0.999):
        k = int(np.ceil((n_calibration + 1) * confidence))
        count = betabinom(n_test, k, n_calibration + 1 - k)
        tail = (1 - level) / 2
        return count.ppf(tail) / n_test, count.ppf(1 - tail) / n_test

    return band


@pytest.fixture(scope="session")
def foreign_plant():
    """``foreign_plant.py``: a plant the package's model does not describe.

    A standalone module beside the tests, loaded by its path.
    """
    file = Path(__file__).with_name("foreign_plant.py")
    spec = importlib.util.spec_from_file_location("foreign_plant", file)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
