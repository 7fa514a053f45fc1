"""Checkpoint and resume of PSOSearchCV, including a search killed mid-run."""

import io
import json
import os
import pickle
import signal
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest
from sklearn.datasets import make_regression
from sklearn.linear_model import Lasso, Ridge
from sklearn.model_selection import KFold
from sklearn.pipeline import Pipeline
from sklearn.tree import DecisionTreeRegressor

from sklearn_qann import Categorical, PSOSearchCV, Real
from sklearn_qann.search import _checkpoint

# Timing columns legitimately differ between runs; everything else must match.
TIMING = ("mean_fit_time", "std_fit_time", "mean_score_time", "std_score_time")

N_PARTICLES, N_ITERATIONS, N_SPLITS = 4, 5, 3
FITS_PER_STEP = N_PARTICLES * N_SPLITS


def make_data():
    return make_regression(n_samples=60, n_features=5, noise=10.0, random_state=0)


def make_search(path=None, **kwargs):
    # An unseeded shuffling splitter: only the stored splits make resume exact.
    params = dict(
        n_particles=N_PARTICLES,
        n_iterations=N_ITERATIONS,
        cv=KFold(N_SPLITS, shuffle=True),
        random_state=0,
        checkpoint_path=path,
    )
    params.update(kwargs)
    return PSOSearchCV(
        Ridge(), {"alpha": Real(1e-3, 1e3, prior="log-uniform")}, **params
    )


def assert_same_results(a, b):
    assert set(a.cv_results_) == set(b.cv_results_)
    for key, value in a.cv_results_.items():
        if key in TIMING:
            continue
        if key == "params":
            assert value == b.cv_results_[key]
        else:
            np.testing.assert_array_equal(
                np.asarray(value), np.asarray(b.cv_results_[key]), err_msg=key
            )
    assert a.best_params_ == b.best_params_
    assert a.best_score_ == b.best_score_
    np.testing.assert_array_equal(a.convergence_curve_, b.convergence_curve_)
    for key in a.swarm_history_:
        np.testing.assert_array_equal(a.swarm_history_[key], b.swarm_history_[key])


def steps_in(path):
    return _checkpoint.load(path)["swarm"]["n_steps"]


# The child process runs the same search and SIGKILLs itself in the middle of
# a step (at fit number KILL_AT), as a crash or an OOM killer would.
CHILD = textwrap.dedent(
    """
    import os, signal, sys
    import sklearn.model_selection._search as sk_search
    sys.path.insert(0, {tests!r})
    from test_search_checkpoint import make_data, make_search

    kill_at, calls = int(sys.argv[2]), [0]
    original = sk_search._fit_and_score

    def fit_and_score(*args, **kwargs):
        calls[0] += 1
        if calls[0] == kill_at:
            os.kill(os.getpid(), signal.SIGKILL)
        return original(*args, **kwargs)

    sk_search._fit_and_score = fit_and_score
    X, y = make_data()
    make_search(sys.argv[1]).fit(X, y)
    """
)


def test_killed_search_resumes_to_the_uninterrupted_result(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(tests=os.path.dirname(__file__)))
    kill_at = FITS_PER_STEP * 2 + 5  # inside step 3 of 5
    proc = subprocess.run(
        [sys.executable, str(script), str(path), str(kill_at)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    assert steps_in(path) == 2
    assert sorted(os.listdir(tmp_path)) == ["child.py", "search.ckpt"]  # no temp file

    resumed = make_search(path).fit(X, y)
    assert resumed.resumed_from_ == 2 and resumed.n_iterations_ == N_ITERATIONS
    assert steps_in(path) == N_ITERATIONS

    # The uninterrupted reference: same seed, and the folds the killed run drew
    # from its unseeded KFold (stored in the checkpoint, which is what makes
    # the resume exact even for an unseeded splitter).
    folds = _checkpoint.load(path)["splits"]
    reference = make_search(cv=folds).fit(X, y)
    assert_same_results(resumed, reference)


def test_finished_search_extends_and_refits_from_its_checkpoint(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    cv = KFold(N_SPLITS, shuffle=True, random_state=0)
    make_search(path, cv=cv, n_iterations=2).fit(X, y)
    assert steps_in(path) == 2
    # A larger n_iterations extends the finished search ...
    resumed = make_search(path, cv=cv).fit(X, y)
    assert resumed.resumed_from_ == 2
    reference = make_search(cv=cv).fit(X, y)
    assert_same_results(resumed, reference)
    # ... and fitting the finished search again re-scores only its last step.
    again = make_search(path, cv=cv).fit(X, y)
    assert again.resumed_from_ == N_ITERATIONS
    assert_same_results(again, reference)


def test_resume_refuses_other_arguments_or_data(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    make_search(path, n_iterations=1).fit(X, y)
    with pytest.raises(
        ValueError, match=r"different arguments or data \(differing: c1\)"
    ):
        make_search(path, c1=1.0).fit(X, y)
    with pytest.raises(ValueError, match=r"differing: param_space"):
        PSOSearchCV(
            Ridge(),
            {"alpha": Real(1e-3, 1e2, prior="log-uniform")},
            n_particles=N_PARTICLES,
            cv=KFold(N_SPLITS, shuffle=True),
            random_state=0,
            checkpoint_path=path,
        ).fit(X, y)
    with pytest.raises(ValueError, match=r"differing: y"):
        make_search(path).fit(X, y + 1.0)
    with pytest.raises(ValueError, match=r"differing: estimator"):
        make_search(path).set_params(estimator=Ridge(fit_intercept=False)).fit(X, y)
    # n_jobs, verbose and the stopping rules do not change the results.
    make_search(path, n_jobs=1, verbose=0, n_iterations=2, patience=3).fit(X, y)
    assert steps_in(path) == 2


def test_checkpoint_with_more_steps_than_n_iterations(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    make_search(path, n_iterations=3).fit(X, y)
    with pytest.raises(ValueError, match=r"holds 3 steps, more than n_iterations=2"):
        make_search(path, n_iterations=2).fit(X, y)


def test_checkpoint_folder_must_exist(tmp_path):
    X, y = make_data()
    with pytest.raises(
        ValueError, match=r"checkpoint_path=.*: the folder .*missing.* does not"
    ):
        make_search(tmp_path / "missing" / "search.ckpt").fit(X, y)


# --------------------------------------------------------------------------- #
# The checkpoint is data: JSON and NumPy arrays, never a pickle
# --------------------------------------------------------------------------- #


class CreatesMarker:
    """Unpickling this creates the file ``marker``: code run by a file's bytes."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def written_checkpoint(tmp_path, **kwargs):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    make_search(path, n_iterations=2, **kwargs).fit(X, y)
    return X, y, path


def members(path):
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def rewrite(path, manifest=None, **replaced):
    """Write the archive at ``path`` again, with members or the manifest changed."""
    contents = members(path)
    if manifest is not None:
        old = json.loads(contents["state.json"])
        contents["state.json"] = json.dumps(manifest(old)).encode()
    contents.update({f"{k}.npy": v for k, v in replaced.items()})
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in contents.items():
            archive.writestr(name, data)


def test_checkpoint_is_json_and_arrays_not_a_pickle(tmp_path):
    _, _, path = written_checkpoint(tmp_path)
    data = path.read_bytes()
    assert data[:1] != b"\x80"  # no pickle protocol 2-5 opening
    assert data[:4] == b"PK\x03\x04"
    with pytest.raises(pickle.UnpicklingError):
        pickle.loads(data)

    def strict(name):
        raise AssertionError(f"state.json holds {name}")

    manifest = json.loads(members(path)["state.json"], parse_constant=strict)
    assert manifest["format"] == "sklearn-qann PSOSearchCV checkpoint"
    assert manifest["version"] == _checkpoint.CHECKPOINT_VERSION == 2
    assert manifest["state"]["swarm"]["rng_class"] == "PCG64"
    # NumPy reads every array without pickle; the JSON is a plain member.
    with np.load(path, allow_pickle=False) as npz:
        arrays = [npz[name] for name in npz.files if name != "state.json"]
        assert npz["state.json"] == members(path)["state.json"]
    assert arrays and not any(a.dtype.hasobject for a in arrays)
    # The same state writes the same bytes.
    state = _checkpoint.load(path)
    _checkpoint.save(tmp_path / "again.ckpt", state)
    assert (tmp_path / "again.ckpt").read_bytes() == data


@pytest.mark.parametrize("protocol", [2, 3, 4, 5])
def test_old_pickle_checkpoint_is_refused_and_never_unpickled(tmp_path, protocol):
    X, y = make_data()
    marker = tmp_path / "marker"
    payload = pickle.dumps({"version": 1, "swarm": CreatesMarker(marker)}, protocol)
    # The payload does what the test says: unpickled, it creates its marker.
    probe = tmp_path / "probe"
    pickle.loads(pickle.dumps(CreatesMarker(probe), protocol))
    assert probe.exists()

    path = tmp_path / "search.ckpt"
    path.write_bytes(payload)
    with pytest.raises(
        ValueError,
        match=r"search.ckpt' is a pickled PSOSearchCV checkpoint, written by an "
        r"earlier version of sklearn-qann.*pickles are never loaded",
    ):
        make_search(path).fit(X, y)
    assert not marker.exists()
    assert path.read_bytes() == payload  # left for the user to delete


def test_foreign_files_are_not_checkpoints(tmp_path):
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(
        ValueError,
        match=r"search.ckpt' is not a PSOSearchCV checkpoint: it does not begin "
        r"as one \(first bytes b'not '\)",
    ):
        make_search(path).fit(X, y)
    path.write_bytes(b"")
    with pytest.raises(ValueError, match=r"first bytes b''"):
        make_search(path).fit(X, y)
    # A protocol-0 pickle is no zip archive either: refused, never unpickled.
    marker = tmp_path / "marker"
    path.write_bytes(pickle.dumps(CreatesMarker(marker), protocol=0))
    with pytest.raises(ValueError, match=r"is not a PSOSearchCV checkpoint"):
        make_search(path).fit(X, y)
    assert not marker.exists()
    # An .npz of someone else's arrays.
    with open(path, "wb") as f:
        np.savez(f, x=np.arange(3))
    with pytest.raises(
        ValueError, match=r"not a PSOSearchCV checkpoint: a zip archive without "
    ):
        make_search(path).fit(X, y)
    # A zip archive with a state.json of another format.
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("state.json", json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match=r"does not say format 'sklearn-qann "):
        make_search(path).fit(X, y)


def test_truncated_checkpoint(tmp_path):
    X, y, path = written_checkpoint(tmp_path)
    data = path.read_bytes()
    for size in (len(data) // 2, len(data) - 10, 4):
        path.write_bytes(data[:size])
        with pytest.raises(
            ValueError,
            match=r"Cannot read the checkpoint .*search.ckpt': it is truncated or "
            r"damaged \(BadZipFile",
        ):
            make_search(path, n_iterations=3).fit(X, y)


def test_corrupted_checkpoint(tmp_path):
    X, y, path = written_checkpoint(tmp_path)
    data = bytearray(path.read_bytes())
    at = data.index(b'"n_steps":2')
    data[at + 10 : at + 11] = b"7"  # the zip's CRC no longer matches
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"truncated or damaged \(BadZipFile: Bad CRC"):
        make_search(path, n_iterations=3).fit(X, y)


def test_tampered_checkpoint_runs_nothing(tmp_path):
    X, y, path = written_checkpoint(tmp_path)
    good = path.read_bytes()
    marker = tmp_path / "marker"
    # An array member swapped for a pickled object array: never unpickled.
    evil = io.BytesIO()
    np.save(evil, np.array([CreatesMarker(marker)], dtype=object), allow_pickle=True)
    rewrite(path, a1=evil.getvalue())
    with pytest.raises(
        ValueError,
        match=r"truncated or damaged \(ValueError: Object arrays cannot be loaded "
        r"when allow_pickle=False\)",
    ):
        make_search(path, n_iterations=3).fit(X, y)
    assert not marker.exists()

    tampered = {
        "a NumPy object scalar": (
            lambda m: {
                **m,
                "state": {**m["state"], "x": {"$scalar": "|O", "value": 1}},
            },
            r"a NumPy scalar of dtype object holds 1",
        ),
        "an unknown tag": (
            lambda m: {**m, "state": {**m["state"], "x": {"$class": "os.system"}}},
            r"unknown tags \['\$class'\]",
        ),
        "a missing array": (
            lambda m: {**m, "state": {**m["state"], "x": {"$array": "a999"}}},
            r"the array 'a999' is missing",
        ),
        "a missing part of the state": (
            lambda m: {
                **m,
                "state": {k: v for k, v in m["state"].items() if k != "splits"},
            },
            r"the state lacks splits",
        ),
        "a bit generator's name": (
            lambda m: _set(m, ("state", "swarm", "rng_class"), "seed"),
            r"rng_class='seed' is not a bit generator",
        ),
        "a category out of range": (
            lambda m: _set(
                m, ("state", "results", "params"), [{"alpha": {"$category": 9}}]
            ),
            r"Category\(9\) is not a category of the search space's 'alpha'",
        ),
    }
    for what, (edit, message) in tampered.items():
        path.write_bytes(good)
        rewrite(path, manifest=edit)
        with pytest.raises(ValueError, match=r"truncated or damaged .*" + message):
            make_search(path, n_iterations=3).fit(X, y)
        assert not marker.exists(), what


def _set(manifest, keys, value):
    node = manifest
    for key in keys[:-1]:
        node = node[key]
    node[keys[-1]] = value
    return manifest


@pytest.mark.parametrize("version", [1, 3, "2"])
def test_checkpoint_of_another_version(tmp_path, version):
    X, y, path = written_checkpoint(tmp_path)
    rewrite(path, manifest=lambda m: {**m, "version": version, "written_by": "x 9"})
    with pytest.raises(
        ValueError,
        match=rf"search.ckpt' is of checkpoint version {version!r} \(written by "
        r"x 9\); this version of sklearn-qann reads version 2 only",
    ):
        make_search(path, n_iterations=3).fit(X, y)


def test_every_kind_of_value_round_trips(tmp_path):
    state = {
        "none": None,
        "flags": [True, False],
        "big": 2**127 + 1,
        "floats": [0.1, -0.0, float("nan"), float("inf"), -float("inf")],
        "numpy": [
            np.float64(0.1),
            np.float32(0.3),
            np.float16(2.5),
            np.int8(-3),
            np.uint64(2**64 - 1),
            np.bool_(True),
            np.float64("nan"),
            np.complex128(1 + 2j),
            np.longdouble(1) / 3,
        ],
        "arrays": [np.arange(6, dtype=np.int32).reshape(2, 3), np.array(1.5)],
        "stacked": [np.full(3, i, dtype=np.float32) for i in range(4)],
        "scalars": [np.array(i / 7) for i in range(3)],
        "empty": [],
        "tuple": (1, "two", (3.0,)),
        "int keys": {1: "a", 2: "b"},
        "$tagged": {"$array": "not an array"},
        "mixed": [np.zeros(2), np.zeros(3), 1],
        "float column": [0.5, float("nan"), -float("inf"), 1e-300],
        "int columns": [[1, -(2**63), 2**63 - 1], [0, 2**63]],
        "bool column": [True, False, True],
        "number mix": [1, 1.0, True, np.float64(1.0)],
        "numpy column": [np.float64(0.5), np.float64("nan"), np.float64(-1e300)],
        "numpy ints": [np.int32(3), np.int32(-4)],
        "numpy mix": [np.float32(1), np.float64(1)],
        "table": [
            {"score": 0.5, "n": 3, "ok": True, "error": None, "health": {"a": False}},
            {
                "score": np.nan,
                "n": 4,
                "ok": False,
                "error": "Traceback",
                "health": {"a": True},
            },
        ],
        "ragged tables": [[{"a": 1}, {"b": 2}], [{}, {}], [{"a": 1}, {"a": 2, "b": 3}]],
    }
    path = tmp_path / "state.ckpt"
    _checkpoint.save(path, state)
    back = _checkpoint.load(path)

    def same(a, b):
        assert type(a) is type(b), (a, b)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape
            np.testing.assert_array_equal(a, b)
        elif isinstance(a, (list, tuple)):
            assert len(a) == len(b)
            for x, z in zip(a, b):
                same(x, z)
        elif isinstance(a, dict):
            assert list(a) == list(b)
            for k in a:
                same(a[k], b[k])
        elif isinstance(a, np.generic):
            assert a.dtype == b.dtype
            assert a.tobytes() == b.tobytes()
        elif isinstance(a, float) and np.isnan(a):
            assert np.isnan(b)
        else:
            assert a == b and repr(a) == repr(b)

    same(state, back)


def test_save_refuses_what_is_not_data(tmp_path):
    path = tmp_path / "state.ckpt"
    _checkpoint.save(path, {"a": 1})
    before = path.read_bytes()
    refused = {
        r"the state\['a'\]\[1\] is a builtins.object object": {"a": [1, object()]},
        r"the state\['m'\] is a sklearn.linear_model._ridge.Ridge object": {
            "m": Ridge()
        },
        r"the state\['x'\] is a NumPy array of Python objects": {
            "x": np.array([None], dtype=object)
        },
        r"the state\['s'\]\[0\] is a builtins.set object": {"s": [{1}]},
    }
    for message, state in refused.items():
        with pytest.raises(TypeError, match=message + r", which is not data"):
            _checkpoint.save(path, state)
    assert path.read_bytes() == before  # nothing was written
    assert os.listdir(tmp_path) == ["state.ckpt"]


def test_categories_may_be_estimators(tmp_path):
    # A Categorical of estimators is written as positions in the search space
    # (which the fingerprint pins), and the resume ends as an uninterrupted run.
    X, y = make_data()
    path = tmp_path / "search.ckpt"
    space = {
        "model": Categorical([Ridge(), Lasso(alpha=0.5), DecisionTreeRegressor()]),
        "model__random_state": Categorical([0]),
    }
    cv = KFold(N_SPLITS, shuffle=True, random_state=0)

    def search(**kwargs):
        pipe = Pipeline([("model", Ridge())])
        return PSOSearchCV(pipe, space, n_particles=N_PARTICLES, cv=cv, **kwargs)

    search(n_iterations=2, random_state=0, checkpoint_path=path).fit(X, y)
    manifest = json.loads(members(path)["state.json"])
    # The candidates are a table, a column per parameter.
    params = manifest["state"]["results"]["params"]
    assert params["$records"] == ["model", "model__random_state"]
    models = params["columns"][0]
    assert len(models) == 2 * N_PARTICLES
    assert {tuple(m) for m in models} == {("$category",)}
    assert {m["$category"] for m in models} <= {0, 1, 2}
    resumed = search(n_iterations=4, random_state=0, checkpoint_path=path).fit(X, y)
    assert resumed.resumed_from_ == 2
    reference = search(n_iterations=4, random_state=0).fit(X, y)
    assert_same_results(resumed, reference)
    assert {type(p["model"]) for p in resumed.cv_results_["params"]} > {Ridge}


def test_save_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "state.ckpt"
    _checkpoint.save(path, {"a": 1})

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    # Interrupted while the temporary file is being written.
    monkeypatch.setattr(_checkpoint.zipfile.ZipFile, "writestr", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _checkpoint.save(path, {"a": 2})
    monkeypatch.undo()
    assert _checkpoint.load(path)["a"] == 1  # the old state survives intact
    assert os.listdir(tmp_path) == ["state.ckpt"]  # and no temp file is left
