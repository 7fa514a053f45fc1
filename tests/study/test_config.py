"""Study presets and the validation of their settings."""

import pickle

import pytest

from sklearn_qann.study import PRESETS, StudyError
from sklearn_qann.study._config import (
    ADDED_SETTINGS,
    differing_settings,
    make_settings,
)
from sklearn_qann.study._settings import SETTING_NAMES


def test_presets_hold_the_papers_settings_and_a_quick_one():
    paper = make_settings("paper")
    assert (paper.n_train, paper.n_val, paper.n_trials) == (1000, 100, 100)
    assert (paper.n_particles, paper.n_iterations, paper.epochs) == (
        50,
        100,
        5000,
    )
    quick = make_settings()
    assert quick.preset == "quick" and quick.n_trials >= 10
    assert quick.noise_mm == (0.0, 0.1, 1.0, 5.0)
    assert quick.protocols == ("paper", "standardised")
    assert set(PRESETS) == {"quick", "paper"}
    # The robustness section: [training, test] robots and trials.
    assert paper.robustness_robots == (1000, 200)
    assert paper.robustness_trials >= 3
    n_train, n_test = quick.robustness_robots
    assert n_train < 1000 and n_test < 200 and 1 <= quick.robustness_trials <= 3


def test_overrides_and_normalisation():
    s = make_settings(
        "quick",
        {"n_trials": 2, "noise_mm": [5, 0, 5], "protocols": "standardised", "seed": 3},
    )
    assert s.n_trials == 2 and s.noise_trials == 2
    assert s.noise_mm == (0.0, 5.0)
    assert s.protocols == ("standardised",) and s.seed == 3
    both = make_settings("quick", {"protocols": "both"})
    assert both.protocols == ("paper", "standardised")
    s = make_settings("quick", {"robustness_robots": (40, 20), "robustness_trials": 0})
    assert s.robustness_robots == (40, 20) and s.robustness_trials == 0


def test_a_folder_from_before_an_added_setting_is_no_other_study():
    new = make_settings()
    stored = new.to_dict()  # as config.json holds it
    old = {k: v for k, v in stored.items() if k not in ADDED_SETTINGS}
    assert differing_settings(old, new) == []
    assert differing_settings({**stored, "robustness_trials": 1}, new) == [
        "robustness_trials"
    ]
    assert differing_settings({**old, "n_trials": 2}, new) == ["n_trials"]
    assert differing_settings({**stored, "gone": 1}, new) == ["gone"]
    assert differing_settings(None, new) == list(stored)


def test_an_additive_setting_adds_work_to_a_folder_without_refusal():
    new = make_settings("quick", {"search_splits": 3})
    assert differing_settings(make_settings().to_dict(), new) == []
    # Stopping the swarm is no added work: a folder without it is another study.
    old = {k: v for k, v in new.to_dict().items() if k != "swarm_patience"}
    assert differing_settings(old, new) == ["swarm_patience"]


def test_the_learning_curve_and_the_swarms_stopping_rule():
    paper = make_settings("paper")
    assert paper.learning_sizes == (25, 50, 100, 200, 500, 1000)
    assert paper.learning_trials >= 20
    # Every swarm stops on patience; each is repeated with its own seeds.
    assert paper.swarm_patience == 5 and paper.swarm_tol == 1e-4
    assert paper.search_splits == 0
    assert paper.search_dtype == "float32"
    assert paper.swarm_seeds == 3 and make_settings().swarm_seeds == 2
    assert make_settings("quick", {"swarm_seeds": 1}).swarm_seeds == 1
    s = make_settings(
        "quick", {"n_trials": 2, "learning_sizes": [50, 25, 50], "learning_trials": 9}
    )
    assert s.learning_sizes == (25, 50) and s.learning_trials == 2


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"preset": "huge"}, r"preset must be one of \['paper', 'quick'\], got 'huge'"),
        ({"n_trials": 0}, r"n_trials must be >= 1, got 0"),
        ({"epochs": 2.5}, r"epochs must be an integer >= 1, got 2.5"),
        ({"noise_mm": [-1.0]}, r"noise must be finite and >= 0 \(mm\), got -1.0"),
        ({"noise_mm": []}, r"noise needs at least one level"),
        ({"protocols": "raw"}, r"protocol must be one of .* got 'raw'"),
        ({"seed": -2}, r"seed must be an integer >= 0, got -2"),
        ({"robustness_trials": -1}, r"robustness_trials must be >= 0, got -1"),
        ({"robustness_trials": True}, r"robustness_trials must be an integer >= 0"),
        (
            {"robustness_robots": [100]},
            r"robustness_robots must be two integers >= 1 \(training and test "
            r"robots\), got \[100\]",
        ),
        ({"robustness_robots": [100, 0]}, r"robustness_robots must be two integers"),
        ({"robustness_robots": "100,50"}, r"robustness_robots must be two integers"),
        ({"bogus": 1}, r"unknown study setting 'bogus'"),
        ({"learning_trials": -1}, r"learning_trials must be >= 0, got -1"),
        (
            {"learning_sizes": [25, 5000]},
            r"learning_sizes must be at most n_train \(200\), got 5000",
        ),
        ({"learning_sizes": [1]}, r"learning_sizes must be integers >= 2, got 1"),
        ({"learning_sizes": "25"}, r"learning_sizes must be a list of integers"),
        ({"swarm_patience": -1}, r"swarm_patience must be >= 0, got -1"),
        ({"swarm_tol": -1.0}, r"swarm_tol must be a finite number >= 0, got -1.0"),
        ({"search_splits": 1}, r"search_splits must be 0 \(left out\) or >= 2"),
        ({"search_splits": -2}, r"search_splits must be >= 0, got -2"),
        ({"swarm_seeds": 0}, r"swarm_seeds must be >= 1, got 0"),
        (
            {"search_dtype": "float16"},
            r"search_dtype must be 'float32' or 'float64', got 'float16'",
        ),
    ],
)
def test_bad_settings_name_the_setting_and_value(kwargs, match):
    overrides = dict(kwargs)
    preset = overrides.pop("preset", "quick")
    with pytest.raises(StudyError, match=match) as info:
        make_settings(preset, overrides)
    # The error carries the setting: no one parses it back out of the text.
    (name,) = kwargs
    assert info.value.setting == name


def test_a_study_error_keeps_its_setting_through_pickling():
    error = pickle.loads(pickle.dumps(StudyError("seed must be >= 0.", "seed")))
    assert str(error) == "seed must be >= 0." and error.setting == "seed"
    assert StudyError("no one setting").setting is None


def test_settings_are_frozen_and_stored_as_config_json_holds_them():
    s = make_settings("quick", {"n_trials": 2})
    with pytest.raises(AttributeError, match="cannot assign"):
        s.n_trials = 3
    stored = s.to_dict()
    assert list(stored) == list(SETTING_NAMES)
    assert stored["noise_mm"] == [0.0, 0.1, 1.0, 5.0] and stored["n_trials"] == 2
    assert stored["protocols"] == ["paper", "standardised"]
    again = {k: v for k, v in stored.items() if k != "preset"}
    assert make_settings(stored["preset"], again) == s
