"""Identifier files are data: written by skops, loaded with a closed trust list."""

import pickle
import zipfile

import numpy as np
import pytest
import skops.io as sio

from sklearn_qann.identify import IdentifierFileError, load_identifier, save_identifier


def test_round_trip_predicts_the_same(small_identifier, small_identifier_file):
    loaded = load_identifier(small_identifier_file)
    X = np.tile(small_identifier.feature_range_.mean(axis=0), (3, 1))
    np.testing.assert_array_equal(loaded.predict(X), small_identifier.predict(X))
    np.testing.assert_array_equal(
        loaded.calibration_scores_, small_identifier.calibration_scores_
    )
    assert loaded.config_ == small_identifier.config_
    assert loaded.validation_ == small_identifier.validation_


def test_the_file_is_not_a_pickle(small_identifier_file):
    data = small_identifier_file.read_bytes()
    assert data[:2] == b"PK"  # a zip of JSON and arrays
    with zipfile.ZipFile(small_identifier_file) as z:
        assert "schema.json" in z.namelist()
    types = sio.get_untrusted_types(file=small_identifier_file)
    assert all(
        t.split(".")[0] in {"sklearn_qann", "sklearn", "numpy", "scipy"} for t in types
    )


class Marker:
    """A foreign type: loading it would construct code outside the package."""

    def __init__(self, value=1):
        self.value = value


def test_foreign_types_are_refused(tmp_path):
    file = tmp_path / "foreign.skops"
    sio.dump({"payload": Marker()}, file)
    with pytest.raises(IdentifierFileError, match=r"foreign.skops: refused: .*Marker"):
        load_identifier(file)


def test_a_pickle_is_refused_unopened(tmp_path):
    marker = tmp_path / "ran"

    class Evil:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    file = tmp_path / "evil.skops"
    file.write_bytes(pickle.dumps(Evil()))
    with pytest.raises(
        IdentifierFileError, match=r"evil.skops: not an identifier file"
    ):
        load_identifier(file)
    assert not marker.exists()


@pytest.mark.parametrize("content", [b"", b"not a zip at all", None])
def test_damaged_files(tmp_path, small_identifier_file, content):
    file = tmp_path / "bad.skops"
    data = small_identifier_file.read_bytes()
    file.write_bytes(data[: len(data) // 2] if content is None else content)
    with pytest.raises(IdentifierFileError, match=r"bad.skops: not a"):
        load_identifier(file)


def test_other_objects_and_missing_files(tmp_path):
    file = tmp_path / "array.skops"
    sio.dump(np.arange(3), file)
    with pytest.raises(IdentifierFileError, match=r"holds a ndarray, not a fitted"):
        load_identifier(file)
    with pytest.raises(IdentifierFileError, match=r"nothing.skops: no such file"):
        load_identifier(tmp_path / "nothing.skops")
    with pytest.raises(TypeError, match=r"identifier must be a RobotIdentifier"):
        save_identifier(np.arange(3), tmp_path / "x.skops")
