"""compute.json: each invocation's wall time and phases."""

import json

from sklearn_qann.study._compute import ComputeLog, environment
from sklearn_qann.study._config import make_settings


def test_a_log_is_written_once_work_is_timed(tmp_path):
    s = make_settings("quick", {"search_splits": 2})
    log = ComputeLog(str(tmp_path), s, n_jobs=2)
    log.phase("simulate the robots", 1.5, work=False)
    assert not (tmp_path / "compute.json").exists()  # nothing worked yet
    log.phase("search paper QANN", 3.0)
    (entry,) = json.loads((tmp_path / "compute.json").read_text())["invocations"]
    assert entry["phases"] == {"simulate the robots": 1.5, "search paper QANN": 3.0}
    assert entry["search_splits"] == 2 and entry["n_jobs"] == 2
    # The next invocation adds its own entry beside the first.
    again = ComputeLog(str(tmp_path), s, n_jobs=1, every=0.0)
    again.tick("trials (3 tasks)", again.start)
    invocations = json.loads((tmp_path / "compute.json").read_text())["invocations"]
    assert len(invocations) == 2 and "trials (3 tasks)" in invocations[1]["phases"]
    assert again.invocations == invocations


def test_environment_names_the_versions():
    env = environment()
    assert env["versions"]["scikit-learn"] and env["versions"]["numpy"]
    assert set(env["machine"]) == {"platform", "processor", "cpu_count"}
