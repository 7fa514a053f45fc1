"""The command line: ``sklearn-qann study`` / ``python -m sklearn_qann study``."""

import re
import subprocess
import sys

import pytest

from sklearn_qann.study import _cli, main


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--preset", "huge"], "argument --preset: invalid choice: 'huge'"),
        (["--trials", "0"], "argument --trials: must be >= 1, got 0"),
        (["--trials", "two"], "argument --trials: must be an integer >= 1, got 'two'"),
        (["--noise", "-1"], "argument --noise: must be finite and >= 0 mm, got '-1'"),
        (["--noise", "0,x"], "argument --noise: must be comma-separated numbers in mm"),
        (["--seed", "-3"], "argument --seed: must be >= 0, got -3"),
        (["--n-jobs", "0"], "argument --n-jobs: must not be 0"),
        (["--protocol", "raw"], "argument --protocol: invalid choice: 'raw'"),
        (["--search-splits", "1"], "argument --search-splits: must be >= 2, got 1"),
        (["--swarm-seeds", "0"], "argument --swarm-seeds: must be >= 1, got 0"),
        (["--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(
    argv, needle, tmp_path, capsys
):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as info:
        main(["study", "--out", str(out), *argv])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err, err
    assert re.match(r"sklearn-qann( study)?: error: ", err)
    assert not out.exists()


def test_an_output_path_that_is_a_file_exits_2(tmp_path, capsys):
    target = tmp_path / "report.txt"
    target.write_text("mine")
    with pytest.raises(SystemExit) as info:
        main(["study", "--out", str(target)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "argument --out: out: " in err and "report.txt' is a file" in err
    assert target.read_text() == "mine"


def test_options_map_to_run_study(monkeypatch):
    calls = []
    monkeypatch.setattr(_cli, "run_study", lambda *a, **k: calls.append((a, k)))
    assert (
        main(
            [
                "study",
                "--preset",
                "paper",
                "--trials",
                "7",
                "--n-jobs",
                "2",
                "--out",
                "o",
                "--noise",
                "0,2.5",
                "--protocol",
                "paper",
                "--seed",
                "4",
                "--fresh",
                "--scheduler",
                "tcp://h:8786",
                "--search-splits",
                "3",
                "--swarm-seeds",
                "4",
            ]
        )
        == 0
    )
    ((args, kwargs),) = calls
    assert args == ("paper",)
    assert kwargs == dict(
        out="o",
        n_trials=7,
        noise_mm=[0.0, 2.5],
        protocols="paper",
        seed=4,
        n_jobs=2,
        scheduler="tcp://h:8786",
        fresh=True,
        search_splits=3,
        swarm_seeds=4,
        search_seeds=None,
    )
    calls.clear()
    main([])  # the study is the default command, on the quick preset
    ((args, kwargs),) = calls
    assert args == ("quick",) and kwargs["n_jobs"] == -1 and kwargs["fresh"] is False
    assert kwargs["swarm_seeds"] is None  # the preset's


def test_python_dash_m_has_the_study_command():
    result = subprocess.run(
        [sys.executable, "-m", "sklearn_qann", "study", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    for option in (
        "--preset",
        "--trials",
        "--n-jobs",
        "--out",
        "--noise",
        "--protocol",
        "--seed",
        "--scheduler",
        "--fresh",
        "--search-splits",
        "--swarm-seeds",
    ):
        assert option in result.stdout


@pytest.mark.parametrize(
    ("setting", "flag"),
    [
        ("n_trials", "--trials"),
        ("noise_mm", "--noise"),
        ("scheduler", "--scheduler"),
        ("search_splits", "--search-splits"),
        ("swarm_seeds", "--swarm-seeds"),
    ],
)
def test_a_study_error_names_the_option_of_its_setting(
    setting, flag, monkeypatch, capsys
):
    from sklearn_qann.study import StudyError

    def refuse(*args, **kwargs):
        raise StudyError(f"{setting} is bad", setting=setting)

    monkeypatch.setattr(_cli, "run_study", refuse)
    with pytest.raises(SystemExit) as info:
        main(["study"])
    assert info.value.code == 2
    assert capsys.readouterr().err == (
        f"sklearn-qann study: error: argument {flag}: {setting} is bad\n"
    )


def test_a_study_error_of_no_one_setting_is_shown_as_it_is(monkeypatch, capsys):
    from sklearn_qann.study import StudyError

    monkeypatch.setattr(
        _cli, "run_study", lambda *a, **k: (_ for _ in ()).throw(StudyError("busy"))
    )
    with pytest.raises(SystemExit):
        main(["study"])
    assert capsys.readouterr().err == "sklearn-qann study: error: busy\n"
