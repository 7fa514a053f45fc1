"""The settings object and the labels of trials.csv's splits."""

import dataclasses

import pytest

from sklearn_qann.robot import param_units
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._settings import (
    ROBOT_RANGES,
    TABLE3,
    TARGETS,
    UNITS,
    is_main_random,
    is_randomised,
)


def test_the_targets_units_are_the_robots():
    assert TARGETS == ("mass", "inertia") == tuple(ROBOT_RANGES)
    assert UNITS == {"mass": "kg", "inertia": "kg m^2"}
    assert UNITS == {t: param_units()[t] for t in TARGETS}


@pytest.mark.parametrize(
    "fitness_splits, label",
    [
        (0, "200/100 random"),
        (1, "200/100 random"),
        (3, "200/100 random, 3-split fitness"),
    ],
)
def test_random_split_labels(fitness_splits, label):
    assert make_settings().random_split(fitness_splits) == label


def test_random_split_labels_of_each_swarm_seed_and_of_the_table3_rates():
    s = make_settings()
    assert s.random_split(swarm_seed=0) == "200/100 random"
    assert s.random_split(swarm_seed=1) == "200/100 random, swarm seed 1"
    assert s.random_split(3, swarm_seed=2) == (
        "200/100 random, 3-split fitness, swarm seed 2"
    )
    assert s.random_split(table3=True) == f"200/100 random, {TABLE3}"
    assert TABLE3 == "Table 3 rates"
    for split in (s.random_split(swarm_seed=1), s.random_split(table3=True)):
        assert is_randomised(split) and not is_main_random(split)


def test_split_labels_say_what_they_are():
    assert is_randomised("200/100 random") and is_main_random("200/100 random")
    fitness = "200/100 random, 3-split fitness"
    assert is_randomised(fitness) and not is_main_random(fitness)
    for split in ("50/21", "noise", "learning", "robustness"):
        assert not is_randomised(split) and not is_main_random(split)


def test_the_noise_sweep_runs_the_standardised_protocol_when_it_can():
    s = make_settings()
    assert s.noise_protocol == "standardised"
    assert dataclasses.replace(s, protocols=("paper",)).noise_protocol == "paper"
