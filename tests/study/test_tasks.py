"""Seeds, search keys and task keys: the names the records are saved under."""

import dataclasses
import math

import pytest

from sklearn_qann.study._config import make_settings
from sklearn_qann.study._tasks import (
    GRID_TRAIN,
    SearchKey,
    Task,
    derived_seeds,
    one_split,
    search_keys,
    seed_of,
    tuned_sizes,
)


def test_seed_of_is_reproducible_and_apart_per_use():
    assert seed_of(0, "trial", 3) == seed_of(0, "trial", 3)
    assert seed_of(0, "trial", 3) != seed_of(0, "trial", 4)
    assert seed_of(0, "trial", 3) != seed_of(1, "trial", 3)
    assert 0 <= seed_of(0, "pool") < 2**32
    # The stored studies' seeds: changing this changes every number.
    assert seed_of(0, "pool") == 1147421965  # config.json of the quick study


def test_derived_seeds_name_every_use():
    s = make_settings("quick", {"n_trials": 2, "robustness_trials": 1})
    seeds = derived_seeds(s)
    assert list(seeds) == [
        "pool",
        "splits",
        "tuning",
        "search_cv",
        "search_network",
        "swarm",
        "swarm_repeats",
        "trials",
        "robustness",
    ]
    assert seeds["trials"] == [seed_of(0, "trial", 0), seed_of(0, "trial", 1)]
    assert list(seeds["swarm"]) == ["paper", "standardised"]
    assert seeds["robustness"] == [seed_of(0, "robustness", 0)]
    # The quick preset repeats each swarm once more, with seeds of its own;
    # the first repeat keeps the seeds the study has always used.
    assert s.swarm_seeds == 2
    (repeat,) = seeds["swarm_repeats"]
    assert repeat == {
        "swarm": {p: seed_of(0, "swarm", p, 1) for p in ("paper", "standardised")},
        "search_cv": seed_of(0, "search-cv", 1),
        "search_network": seed_of(0, "search-net", 1),
    }
    assert seeds["swarm"]["paper"] == seed_of(0, "swarm", "paper")
    assert repeat["swarm"]["paper"] != seeds["swarm"]["paper"]
    one = make_settings("quick", {"swarm_seeds": 1})
    assert derived_seeds(one)["swarm_repeats"] == []
    assert len(derived_seeds(make_settings("paper"))["swarm_repeats"]) == 2


def test_search_key_names():
    key = SearchKey("paper", "QANN")
    assert (key.name, key.record_key, key.label) == (
        "paper_QANN",
        "search_paper_QANN",
        "search paper QANN",
    )
    key = SearchKey("paper", "CANN", 3)
    assert (key.name, key.record_key, key.label) == (
        "paper_CANN_splits3",
        "search_paper_CANN_splits3",
        "search paper CANN, 3-split fitness",
    )
    key = SearchKey("paper", "QANN", seed=1)
    assert (key.name, key.record_key, key.label) == (
        "paper_QANN_seed1",
        "search_paper_QANN_seed1",
        "search paper QANN, swarm seed 1",
    )
    key = SearchKey("standardised", "CANN", size=50)
    assert (key.name, key.label) == (
        "standardised_CANN_n50",
        "search standardised CANN, 50 robots",
    )
    assert SearchKey("paper", "QANN", 3, seed=2, size=25).name == (
        "paper_QANN_splits3_seed2_n25"
    )
    assert SearchKey("paper", "QANN") == SearchKey("paper", "QANN", 1, 0, 0)
    assert len({SearchKey("paper", "QANN"), SearchKey("paper", "QANN", 1)}) == 1
    assert SearchKey("paper", "QANN") != SearchKey("paper", "QANN", seed=1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        key.splits = 2


def test_tuned_sizes_are_the_small_sizes_and_the_50_21_split():
    # quick: learning sizes 25, 50, 100, 200 of n_train 200; a quarter is 50.
    assert tuned_sizes(make_settings()) == [25, 50]
    # paper: 25 ... 1000 of 1000; a quarter is 250.
    assert tuned_sizes(make_settings("paper")) == [25, 50, 100, 200]
    # Without the learning curve, the 50/21 split's 50 alone.
    assert tuned_sizes(make_settings("quick", {"learning_trials": 0})) == [50]
    # The paper protocol tunes a learning rate, at every size the same.
    assert tuned_sizes(make_settings("quick", {"protocols": "paper"})) == []
    # Fewer tuning robots than the 50/21 trials' 50: no search at their size.
    assert GRID_TRAIN == 50
    s = make_settings("quick", {"n_train": 40, "n_val": 10, "learning_sizes": [10, 20]})
    assert tuned_sizes(s) == [10]
    s = make_settings("quick", {"n_train": 50, "n_val": 10, "learning_sizes": [10, 20]})
    assert tuned_sizes(s) == [10, 50]


def test_search_keys_are_made_in_one_place():
    networks = ("QANN", "CANN")
    seeds = [
        SearchKey(p, n, seed=k)
        for k in (0, 1)
        for p in ("paper", "standardised")
        for n in networks
    ]
    sizes = [SearchKey("standardised", n, size=m) for m in (25, 50) for n in networks]
    assert search_keys(make_settings()) == seeds + sizes
    assert seeds[:4] == [
        SearchKey("paper", "QANN"),
        SearchKey("paper", "CANN"),
        SearchKey("standardised", "QANN"),
        SearchKey("standardised", "CANN"),
    ]
    keys = search_keys(make_settings("quick", {"search_splits": 3}))
    assert keys == [
        *seeds,
        SearchKey("paper", "QANN", 3),
        SearchKey("paper", "CANN", 3),
        *sizes,
    ]
    # The multi-split fitness is the paper protocol's only, the sizes the
    # standardised protocol's.
    s = make_settings(
        "quick", {"search_splits": 3, "protocols": "standardised", "swarm_seeds": 1}
    )
    assert search_keys(s) == [
        SearchKey("standardised", "QANN"),
        SearchKey("standardised", "CANN"),
        *sizes,
    ]
    s = make_settings("quick", {"protocols": "paper", "swarm_seeds": 3})
    assert search_keys(s) == [
        SearchKey("paper", n, seed=k) for k in range(3) for n in networks
    ]
    searches = {key: key.name for key in keys}
    assert list(one_split(searches).values()) == [k.name for k in keys[:4]]


def _task(**changes):
    task = Task(
        kind="random",
        split="200/100 random",
        protocol="paper",
        network="QANN",
        trial=7,
        seed=123,
        noise_mm=0.0,
        epochs=10,
        params={},
        data={},
    )
    return dataclasses.replace(task, **changes)


@pytest.mark.parametrize(
    "changes, key",
    [
        ({}, "random_paper_QANN_noise0_trial007"),
        ({"variant": "-splits3"}, "random-splits3_paper_QANN_noise0_trial007"),
        ({"kind": "50/21"}, "50-21_paper_QANN_noise0_trial007"),
        (
            {"kind": "noise", "network": "QANN+CANN+LS+LS-cmd", "noise_mm": 0.1},
            "noise_paper_QANN+CANN+LS+LS-cmd_noise0.1_trial007",
        ),
        (
            {"kind": "learning", "variant": "25"},
            "learning25_paper_QANN_noise0_trial007",
        ),
        (
            {"kind": "robustness", "variant": "_rich", "network": "QANN+CANN"},
            "robustness_rich_paper_QANN+CANN_noise0_trial007",
        ),
        ({"variant": "-seed1"}, "random-seed1_paper_QANN_noise0_trial007"),
        ({"variant": "-table3"}, "random-table3_paper_QANN_noise0_trial007"),
        (
            {"kind": "50/21", "variant": "-stratified"},
            "50-21-stratified_paper_QANN_noise0_trial007",
        ),
    ],
)
def test_task_keys_are_the_stored_records_names(changes, key):
    assert _task(**changes).key == key


def test_task_rows_start_with_the_same_columns():
    row = _task().row("LS", "-", 0, 100)
    assert row == {
        "split": "200/100 random",
        "protocol": "-",
        "network": "LS",
        "trial": 7,
        "seed": 123,
        "noise_mm": 0.0,
        "swarm_seed": 0,
        "n_train": 0,
        "n_val": 100,
    }
    assert list(row) == list(_task().row("QANN", "paper", 200, 100))
    assert _task(swarm_seed=2).row("QANN", "paper", 200, 100)["swarm_seed"] == 2
    # Values no swarm tuned (the paper's Table 3 rates): no swarm seed.
    assert math.isnan(
        _task(swarm_seed=None).row("QANN", "paper", 200, 100)["swarm_seed"]
    )
