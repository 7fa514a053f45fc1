"""The searches' settings, tuned values and resumed records."""

import dataclasses

import numpy as np
import pytest

from sklearn_qann.study import _search
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._execute import Workspace
from sklearn_qann.study._search import _search_params, run_searches, tuned_params
from sklearn_qann.study._store import RecordStore
from sklearn_qann.study._tasks import (
    SIZE_PARTICLES,
    SIZE_SPLITS,
    SearchKey,
    derived_seeds,
    search_keys,
    seed_of,
)


class _Log:
    def __init__(self):
        self.phases = []

    def phase(self, name, seconds, *, work=True):
        self.phases.append(name)


def _workspace(tmp_path, progress=False, echo=print):
    store = RecordStore(tmp_path / "records")
    return Workspace(
        str(tmp_path), store, _Log(), n_jobs=1, progress=progress, echo=echo
    )


P = np.array([[1.0, 0.0], [3.0, 4.0]])  # sds 1 and 2


@pytest.mark.parametrize(
    "key, n_splits, n_particles, tol",
    [
        # The paper protocol's scores are in the targets' units: the
        # tolerance in sds times their mean sd (1.5).
        (SearchKey("paper", "QANN"), 1, 20, 0.75),
        (SearchKey("paper", "QANN", seed=1), 1, 20, 0.75),
        (SearchKey("paper", "QANN", 3), 3, 20, 0.75),
        (SearchKey("standardised", "QANN"), 1, 20, 0.5),
        # A search on a few robots: its fitness over 5 splits, 10 particles.
        (SearchKey("standardised", "CANN", size=25), SIZE_SPLITS, SIZE_PARTICLES, 0.5),
    ],
)
def test_every_swarm_stops_on_patience(key, n_splits, n_particles, tol, tmp_path):
    s = make_settings(
        "quick", {"swarm_tol": 0.5, "swarm_patience": 3, "n_particles": 20}
    )
    params = _search_params(s, key, P, "ckpt", _workspace(tmp_path))
    assert params["cv"].get_n_splits() == n_splits
    assert params["n_particles"] == n_particles and params["checkpoint_path"] == "ckpt"
    assert params["patience"] == 3 and params["tol"] == pytest.approx(tol)
    # No patience: every swarm runs all its steps (make_settings reads None
    # as the preset's value, so the settings are changed by hand).
    s = dataclasses.replace(s, swarm_patience=None)
    params = _search_params(s, key, P, "ckpt", _workspace(tmp_path))
    assert "patience" not in params and "tol" not in params
    assert SIZE_SPLITS == 5 and SIZE_PARTICLES == 10


def test_a_repeat_of_a_search_has_seeds_of_its_own(tmp_path):
    s = make_settings("quick", {"seed": 3})
    workspace = _workspace(tmp_path)

    def seeds(key):
        params = _search_params(s, key, P, "ckpt", workspace)
        return params["random_state"], params["cv"].random_state

    # The first repeat keeps the study's seeds; repeat k adds k to each use.
    assert seeds(SearchKey("paper", "QANN")) == (
        seed_of(3, "swarm", "paper"),
        seed_of(3, "search-cv"),
    )
    assert seeds(SearchKey("paper", "CANN", seed=2)) == (
        seed_of(3, "swarm", "paper", 2),
        seed_of(3, "search-cv", 2),
    )
    # Both networks share a repeat's swarm and split: paired.
    assert seeds(SearchKey("paper", "QANN", seed=2)) == seeds(
        SearchKey("paper", "CANN", seed=2)
    )
    assert seeds(SearchKey("standardised", "QANN", size=25)) == (
        seed_of(3, "swarm", "standardised"),
        seed_of(3, "search-cv", "size", 25),
    )
    # The same seeds as config.json records.
    repeat = derived_seeds(s)["swarm_repeats"][0]
    assert seeds(SearchKey("standardised", "QANN", seed=1)) == (
        repeat["swarm"]["standardised"],
        repeat["search_cv"],
    )


def test_tuned_params_are_the_networks_keywords():
    searches = {
        SearchKey("paper", "QANN"): {"param": "learning_rate_init", "best_value": 0.1}
    }
    assert tuned_params(searches) == {
        SearchKey("paper", "QANN"): {"learning_rate_init": 0.1}
    }


def test_run_searches_resumes_and_times_only_new_work(tmp_path, monkeypatch):
    ran = []

    def fake(settings, key, P, workspace):
        ran.append(key)
        record = {"param": "alpha", "best_value": 1.0}
        workspace.store.save(key.record_key, record)
        return record

    monkeypatch.setattr(_search, "run_search", fake)
    lines = []
    workspace = _workspace(tmp_path, progress=True, echo=lines.append)
    workspace.store.save("search_paper_QANN", {"param": "x", "best_value": 2.0})
    s = make_settings("quick", {"search_splits": 2})
    searches = run_searches(s, None, workspace)
    assert list(searches) == search_keys(s)
    assert list(searches)[8:10] == [
        SearchKey("paper", "QANN", 2),
        SearchKey("paper", "CANN", 2),
    ]
    assert len(searches) == 4 * 2 + 2 + 2 * 2  # seeds, splits, sizes 25 and 50
    # The finished search is resumed: not timed, not announced.
    assert workspace.log.phases == [key.label for key in search_keys(s)[1:]]
    assert workspace.log.phases[:2] == ["search paper CANN", "search standardised QANN"]
    assert "search paper QANN, swarm seed 1" in workspace.log.phases
    assert workspace.log.phases[-1] == "search standardised CANN, 50 robots"
    assert lines[0] == "Tuning learning_rate_init by PSO: paper CANN"
    assert lines[-1] == "Tuning alpha by PSO: standardised CANN, 50 robots"
    assert len(lines) == len(searches) - 1
    assert len(ran) == len(searches)  # the fake resumes nothing itself
