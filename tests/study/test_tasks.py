"""Seeds, search keys and task keys: the names the records are saved under."""

import dataclasses

import pytest

from sklearn_qann.study._config import make_settings
from sklearn_qann.study._tasks import (
    SearchKey,
    Task,
    derived_seeds,
    one_split,
    search_keys,
    seed_of,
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
        "trials",
        "robustness",
    ]
    assert seeds["trials"] == [seed_of(0, "trial", 0), seed_of(0, "trial", 1)]
    assert list(seeds["swarm"]) == ["paper", "standardised"]
    assert seeds["robustness"] == [seed_of(0, "robustness", 0)]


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
    assert SearchKey("paper", "QANN") == SearchKey("paper", "QANN", 1)
    assert len({SearchKey("paper", "QANN"), SearchKey("paper", "QANN", 1)}) == 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        key.splits = 2


def test_search_keys_are_made_in_one_place():
    assert search_keys(make_settings()) == [
        SearchKey("paper", "QANN"),
        SearchKey("paper", "CANN"),
        SearchKey("standardised", "QANN"),
        SearchKey("standardised", "CANN"),
    ]
    keys = search_keys(make_settings("quick", {"search_splits": 3}))
    assert keys[4:] == [SearchKey("paper", "QANN", 3), SearchKey("paper", "CANN", 3)]
    # The multi-split fitness is the paper protocol's only.
    s = make_settings("quick", {"search_splits": 3, "protocols": "standardised"})
    assert search_keys(s) == [
        SearchKey("standardised", "QANN"),
        SearchKey("standardised", "CANN"),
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
        "n_train": 0,
        "n_val": 100,
    }
    assert list(row) == list(_task().row("QANN", "paper", 200, 100))
