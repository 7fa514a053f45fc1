"""Identifier files are data: a NumPy archive and a JSON tree, no pickle."""

import copy
import json
import math
import pickle
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from sklearn.preprocessing import StandardScaler

from sklearn_qann.identify import (
    IdentifierFileError,
    RobotIdentifier,
    _persist,
    load_identifier,
    save_identifier,
)
from sklearn_qann.networks import CANNRegressor
from sklearn_qann.robot import log_from_simulation, simulate


@pytest.fixture(scope="module")
def loaded(small_identifier_file):
    return load_identifier(small_identifier_file)


@pytest.fixture(scope="module")
def log():
    run = simulate([10.0], [0.2], noise_std=0.001, random_state=0)
    return log_from_simulation(run, sample_rate=50.0)


def _assert_same(a, b, path="identifier"):
    """Equal to the bit, through estimators, containers and arrays."""
    assert type(a) is type(b), path
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, path
        np.testing.assert_array_equal(a, b, err_msg=path, strict=True)
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (u, v) in enumerate(zip(a, b)):
            _assert_same(u, v, f"{path}[{i}]")
    elif isinstance(a, dict):
        assert list(a) == list(b), path
        for k in a:
            _assert_same(a[k], b[k], f"{path}[{k!r}]")
    elif isinstance(a, float) and math.isnan(a):
        assert math.isnan(b), path
    elif hasattr(a, "get_params") or type(a).__name__ == "TrainHistory":
        assert sorted(vars(a)) == sorted(vars(b)), path
        for k in vars(a):
            _assert_same(getattr(a, k), getattr(b, k), f"{path}.{k}")
    else:
        assert a == b, path


def test_round_trip_predicts_the_same(small_identifier, loaded, log):
    X = np.vstack([small_identifier.profile(log)] * 3)
    for method in ("predict", "predict_interval", "predict_combined"):
        expected = getattr(small_identifier, method)(X)
        _assert_same(getattr(loaded, method)(X), expected, method)
    np.testing.assert_array_equal(
        loaded.identify(log)[0].estimate,
        small_identifier.identify(log)[0].estimate,
        strict=True,
    )
    assert loaded.config_ == small_identifier.config_
    assert loaded.validation_ == small_identifier.validation_


def test_every_fitted_attribute_round_trips(small_identifier, loaded):
    _assert_same(small_identifier, loaded)
    network = loaded.network_.regressor_[-1]
    assert network._network == small_identifier.network_.regressor_[-1]._network
    assert network._optimizer is None


def test_the_file_is_not_a_pickle(small_identifier_file):
    assert small_identifier_file.read_bytes()[:2] == b"PK"  # a zip of .npy files
    with zipfile.ZipFile(small_identifier_file) as z:
        for member in z.namelist():
            assert member.endswith(".npy")
            with z.open(member) as f:
                assert f.read(6) == b"\x93NUMPY"  # not a pickle's b"\x80"
    with np.load(small_identifier_file, allow_pickle=False) as npz:
        arrays = {key: npz[key] for key in npz.files}
    assert not any(a.dtype.hasobject for a in arrays.values())
    header = json.loads(arrays["format.json"].tobytes())
    assert header["format"] == "sklearn-qann identifier" and header["version"] == 1
    assert "skops" not in header["versions"]
    tree = json.loads(arrays["identifier.json"].tobytes())
    assert tree["__estimator__"] == "RobotIdentifier"
    assert {"a0", "a1"} <= set(arrays)


def test_the_name_is_kept(small_identifier, tmp_path):
    file = tmp_path / "robot.identifier"
    save_identifier(copy.copy(small_identifier), file)
    assert [p.name for p in tmp_path.iterdir()] == ["robot.identifier"]


def _rewrite(source, target, **replace):
    """The archive ``source`` with some entries replaced (JSON ones as objects)."""
    with np.load(source, allow_pickle=False) as npz:
        entries = {key: npz[key] for key in npz.files}
    for key, value in replace.items():
        key = key.replace("_json", ".json")
        if isinstance(value, np.ndarray):
            entries[key] = value
        else:
            entries[key] = _persist._json_entry(value)
    with open(target, "wb") as f:
        np.savez(f, **entries)
    return target


def _tree(file):
    with np.load(file, allow_pickle=False) as npz:
        return json.loads(npz["identifier.json"].tobytes())


def _never(*args, **kwargs):
    raise AssertionError("constructed")


def test_foreign_classes_are_refused_before_anything_is_built(
    small_identifier_file, tmp_path, monkeypatch
):
    text = json.dumps(_tree(small_identifier_file))
    assert '"StandardScaler"' in text
    tree = json.loads(text.replace('"StandardScaler"', '"Marker"', 1))
    file = _rewrite(
        small_identifier_file, tmp_path / "foreign.npz", identifier_json=tree
    )
    for cls in (RobotIdentifier, StandardScaler, CANNRegressor):
        monkeypatch.setattr(cls, "__init__", _never)
    with pytest.raises(
        IdentifierFileError,
        match=r"^foreign.npz: refused: it names classes outside sklearn-qann's "
        r"identifier types: \['Marker'\]; nothing was loaded",
    ):
        load_identifier(file)


def test_a_pickle_is_refused_unopened(tmp_path):
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    for name in ("evil.skops", "evil.npz"):
        file = tmp_path / name
        file.write_bytes(pickle.dumps(Evil()))
        with pytest.raises(
            IdentifierFileError, match=rf"^{name}: not an identifier file .*pickle"
        ):
            load_identifier(file)
    assert not marker.exists()


def test_object_arrays_are_refused(small_identifier_file, tmp_path):
    file = _rewrite(
        small_identifier_file, tmp_path / "objects.npz", a0=np.array([{}], object)
    )
    with pytest.raises(
        IdentifierFileError,
        match=r"^objects.npz: refused: it holds arrays of Python objects",
    ):
        load_identifier(file)


def _flipped(data):
    middle = len(data) // 2
    return (
        data[:middle]
        + bytes(b ^ 0xFF for b in data[middle : middle + 64])
        + (data[middle + 64 :])
    )


@pytest.mark.parametrize(
    "damage",
    [
        lambda data: b"",
        lambda data: b"not a zip at all",
        lambda data: np.random.default_rng(0).bytes(4096),
        lambda data: data[: len(data) // 2],
        lambda data: data[:-100],
        _flipped,
    ],
    ids=["empty", "text", "random", "half", "tail", "flipped"],
)
def test_damaged_files(tmp_path, small_identifier_file, damage):
    file = tmp_path / "bad.npz"
    file.write_bytes(damage(small_identifier_file.read_bytes()))
    with pytest.raises(IdentifierFileError, match=r"^bad.npz: not an identifier file"):
        load_identifier(file)


@pytest.mark.parametrize(
    "replace, message",
    [
        ({"format_json": {"format": "something else", "version": 1}}, "format"),
        ({"format_json": [1, 2]}, "format"),
        ({"format_json": {"format": "sklearn-qann identifier"}}, "version None"),
        ({"identifier_json": np.arange(3)}, "not a byte string"),
        ({"identifier_json": np.frombuffer(b"\xff{", np.uint8)}, "utf-8"),
        ({"identifier_json": np.frombuffer(b"{not json", np.uint8)}, "line 1"),
        ({"identifier_json": np.frombuffer(b"NaN", np.uint8)}, "holds NaN"),
    ],
)
def test_damaged_entries(tmp_path, small_identifier_file, replace, message):
    file = _rewrite(small_identifier_file, tmp_path / "entry.npz", **replace)
    with pytest.raises(
        IdentifierFileError, match=rf"^entry.npz: not an identifier file .*{message}"
    ):
        load_identifier(file)


def test_an_archive_without_the_entries(tmp_path):
    file = tmp_path / "plain.npz"
    np.savez(file, x=np.arange(3))
    with pytest.raises(
        IdentifierFileError, match=r"^plain.npz: not an identifier file \(no format"
    ):
        load_identifier(file)
    np.save(tmp_path / "one.npy", np.arange(3))
    with pytest.raises(IdentifierFileError, match=r"^one.npy: .*a single NumPy array"):
        load_identifier(tmp_path / "one.npy")


@pytest.mark.parametrize(
    "tree, message",
    [
        ({"__tuple__": 3}, "a int where a list belongs"),
        ({"__lambda__": "os.system"}, "a node tagged '__lambda__'"),
        ({"__array__": "a999"}, "a missing array 'a999'"),
        ({"__float__": "1e999"}, "a float '1e999'"),
        ({"__scalar__": "|O", "value": 1}, "a scalar of dtype object"),
        ({"__network__": [3]}, "a network of layer sizes"),
    ],
)
def test_a_tree_outside_the_format(tmp_path, small_identifier_file, tree, message):
    file = _rewrite(small_identifier_file, tmp_path / "tree.npz", identifier_json=tree)
    with pytest.raises(
        IdentifierFileError,
        match=rf"^tree.npz: not a loadable identifier file .*{message}",
    ):
        load_identifier(file)


def test_a_newer_format_is_named(tmp_path, small_identifier_file):
    header = {"format": "sklearn-qann identifier", "version": 2, "versions": {}}
    file = _rewrite(small_identifier_file, tmp_path / "new.npz", format_json=header)
    with pytest.raises(
        IdentifierFileError,
        match=r"^new.npz: written in identifier format version 2 .* reads version 1",
    ):
        load_identifier(file)


def test_other_objects_and_missing_files(tmp_path):
    for obj, kind in [
        (np.arange(3), "ndarray"),
        (StandardScaler(), "StandardScaler"),
        (RobotIdentifier(), "RobotIdentifier"),
    ]:
        file = tmp_path / "other.npz"
        _persist._write(obj, file)
        with pytest.raises(
            IdentifierFileError, match=rf"^other.npz: holds a {kind}, not a fitted"
        ):
            load_identifier(file)
    with pytest.raises(IdentifierFileError, match=r"^nothing.npz: no such file"):
        load_identifier(tmp_path / "nothing.npz")
    with pytest.raises(TypeError, match=r"identifier must be a RobotIdentifier"):
        save_identifier(np.arange(3), tmp_path / "x.npz")


class Marker:
    """A foreign class: an identifier file does not store it."""


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_what_the_format_cannot_store_fails_at_save_time(small_identifier, tmp_path):
    for value, what in [
        (Marker(), r"RobotIdentifier.note_: .*test_persist\.Marker"),
        ({"f": np.sin}, r"RobotIdentifier.note_\['f'\]: .* numpy.ufunc"),
        (np.array([None]), r"RobotIdentifier.note_: an array of dtype object"),
    ]:
        identifier = copy.copy(small_identifier)
        identifier.note_ = value
        with pytest.raises(TypeError, match=what):
            save_identifier(identifier, tmp_path / "x.npz")
    assert list(tmp_path.iterdir()) == []
    X, Y = np.random.default_rng(0).normal(size=(2, 30, 3))
    custom = CANNRegressor(
        hidden_layer_sizes=(4,), hidden_activation=(np.sin, np.cos), max_iter=5
    ).fit(X, Y)
    with pytest.raises(TypeError, match=r"hidden_activation.*numpy.ufunc"):
        _persist._write(custom, tmp_path / "custom.npz")


def test_values_round_trip_exactly(tmp_path):
    value = {
        (1, "a"): [math.inf, -math.inf, -0.0, 1e-300, None, True],
        2: (np.float32(0.1), np.int64(-3), np.bool_(True), np.uint8(255)),
        "nan": math.nan,
        "arrays": [np.arange(6).reshape(2, 3).T, np.zeros(0), np.array(1.5)],
    }
    file = tmp_path / "value.npz"
    _persist._write(value, file)
    with np.load(file, allow_pickle=False) as npz:
        entries = {key: npz[key] for key in npz.files}
    back = _persist._Decoder(entries)(json.loads(entries["identifier.json"].tobytes()))
    _assert_same(value, back, "value")


def test_loading_does_not_import_skops(small_identifier_file):
    code = (
        "import sys\n"
        "from sklearn_qann.identify._persist import load_identifier\n"
        f"load_identifier({str(small_identifier_file)!r})\n"
        "assert 'skops' not in sys.modules, 'skops imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
