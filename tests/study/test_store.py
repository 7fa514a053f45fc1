"""Records on disk: JSON, written atomically."""

import os

import numpy as np
import pytest

from sklearn_qann.study._store import RecordStore, write_atomic


def test_records_round_trip_with_numpy_values(tmp_path):
    store = RecordStore(tmp_path / "records")
    assert not store.has("a")
    record = {
        "key": "a",
        "rows": [{"x": np.float64(0.5), "n": np.int64(3), "ok": np.bool_(True)}],
        "curve": np.arange(3.0),
        "pair": (1, 2),
        1: "key made a string",
    }
    store.save("a", record)
    assert store.has("a") and store.path("a").endswith(
        os.path.join("records", "a.json")
    )
    assert store.load("a") == {
        "key": "a",
        "rows": [{"x": 0.5, "n": 3, "ok": True}],
        "curve": [0.0, 1.0, 2.0],
        "pair": [1, 2],
        "1": "key made a string",
    }


def test_write_atomic_replaces_whole_files_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "f.txt"
    write_atomic(str(path), "one")
    write_atomic(str(path), "two")
    assert path.read_text() == "two"
    assert oct(path.stat().st_mode & 0o777) == "0o644"

    with pytest.raises(TypeError):
        write_atomic(str(path), 3)  # not text: nothing replaced
    assert path.read_text() == "two"
    assert sorted(os.listdir(tmp_path)) == ["f.txt"]
