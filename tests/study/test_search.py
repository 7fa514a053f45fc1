"""The searches' settings, tuned values and resumed records."""

import numpy as np
import pytest

from sklearn_qann.study import _search
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._execute import Workspace
from sklearn_qann.study._search import _search_params, run_searches, tuned_params
from sklearn_qann.study._store import RecordStore
from sklearn_qann.study._tasks import SearchKey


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


@pytest.mark.parametrize(
    "key, stops",
    [
        (SearchKey("paper", "QANN"), False),  # the paper's swarm runs every step
        (SearchKey("standardised", "QANN"), True),
        (SearchKey("paper", "QANN", 3), True),
    ],
)
def test_which_swarms_stop_early(key, stops, tmp_path):
    s = make_settings("quick", {"swarm_tol": 0.5, "swarm_patience": 3})
    P = np.array([[1.0, 0.0], [3.0, 2.0]])  # sds 1 and 1
    params = _search_params(s, key, P, "ckpt", _workspace(tmp_path))
    assert params["cv"].get_n_splits() == key.splits
    assert params["n_particles"] == 6 and params["checkpoint_path"] == "ckpt"
    assert ("patience" in params) is stops
    if stops:
        # The paper protocol's scores are in the targets' units, not sds.
        assert params["patience"] == 3 and params["tol"] == pytest.approx(0.5)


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
    assert list(searches) == [
        SearchKey("paper", "QANN"),
        SearchKey("paper", "CANN"),
        SearchKey("standardised", "QANN"),
        SearchKey("standardised", "CANN"),
        SearchKey("paper", "QANN", 2),
        SearchKey("paper", "CANN", 2),
    ]
    assert workspace.log.phases == [
        "search paper CANN",
        "search standardised QANN",
        "search standardised CANN",
        "search paper QANN, 2-split fitness",
        "search paper CANN, 2-split fitness",
    ]
    assert lines[0] == (
        "Tuning learning_rate_init of CANN, paper protocol, by PSO "
        "(6 particles x 4 steps)"
    )
    assert lines[-1].startswith(
        "Tuning learning_rate_init of CANN, paper protocol, fitness over 2 splits"
    )
    assert len(ran) == 6  # the fake resumes nothing itself
