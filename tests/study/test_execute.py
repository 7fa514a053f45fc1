"""The runners by task kind, and running the pending tasks."""

import numpy as np
import pytest

from sklearn_qann.study import _execute
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._execute import RUNNERS, Workspace, run_task, run_tasks
from sklearn_qann.study._robustness import plan_robustness, run_robustness
from sklearn_qann.study._store import RecordStore
from sklearn_qann.study._tasks import Task
from sklearn_qann.study._trials import StudyData, plan_trials, run_fit, run_noise


def _task(kind="random", trial=0, priority=0):
    return Task(
        kind=kind,
        split="s",
        protocol="paper",
        network="QANN",
        trial=trial,
        seed=0,
        noise_mm=0.0,
        epochs=1,
        params={},
        data={},
        priority=priority,
    )


def test_every_planned_kind_has_its_runner():
    s = make_settings(
        "quick", {"n_train": 4, "n_val": 2, "n_trials": 1, "learning_sizes": [2, 4]}
    )
    data = StudyData(
        tuning=np.ones((4, 2)),
        pool=np.ones((6, 2)),
        F_pool=np.ones((6, 20)),
        splits=[(np.arange(4), np.arange(4, 6))],
        grids=[(np.ones((2, 2)), np.ones((1, 2)))],
    )
    tasks = plan_trials(s, data, {}) + plan_robustness(s, {})
    assert {t.kind for t in tasks} == set(RUNNERS)
    assert RUNNERS["random"] is run_fit and RUNNERS["50/21"] is run_fit
    assert RUNNERS["noise"] is run_noise and RUNNERS["robustness"] is run_robustness


def test_run_task_dispatches_on_the_kind(monkeypatch):
    seen = []

    def runner(task):
        seen.append(task.kind)
        return [{"x": 1}], {"d": 2}

    monkeypatch.setitem(RUNNERS, "noise", runner)
    record = run_task(_task("noise"))
    assert seen == ["noise"]
    assert record["key"] == "noise_paper_QANN_noise0_trial000"
    assert record["rows"] == [{"x": 1}] and record["details"] == {"d": 2}
    assert record["seconds"] >= 0
    with pytest.raises(KeyError, match="nonsense"):
        run_task(_task("nonsense"))


class _Log:
    def __init__(self):
        self.phases = {}

    def tick(self, name, started):
        pass

    def phase(self, name, seconds, *, work=True):
        self.phases[name] = seconds


def test_run_tasks_runs_the_pending_ones_first_by_priority(tmp_path, monkeypatch):
    order = []

    def fake(task):
        order.append(task.trial)
        return {
            "key": task.key,
            "rows": [{"trial": task.trial}],
            "details": None,
            "seconds": 0,
        }

    monkeypatch.setattr(_execute, "run_task", fake)
    store = RecordStore(tmp_path / "records")
    tasks = [_task(trial=j, priority=p) for j, p in enumerate([0, 2, 0, 1])]
    store.save(tasks[2].key, {"key": tasks[2].key, "rows": [{"trial": "saved"}]})
    log = _Log()
    workspace = Workspace(folder=str(tmp_path), store=store, log=log, n_jobs=1)
    records = run_tasks(tasks, workspace, "trials (3 tasks)")
    assert order == [1, 3, 0]  # the longest first; the saved one skipped
    assert [r["rows"][0]["trial"] for r in records] == [0, 1, "saved", 3]
    assert list(log.phases) == ["trials (3 tasks)"]
    # Everything saved: nothing runs, nothing is timed.
    order.clear()
    log.phases.clear()
    assert run_tasks(tasks, workspace) == records
    assert order == [] and log.phases == {}
