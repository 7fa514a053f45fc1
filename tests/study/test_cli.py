"""The study command: ``sklearn-qann`` / ``python -m sklearn_qann``."""

import subprocess
import sys

import pytest

from sklearn_qann.study import main, run_study


def test_run_study_prints_the_table(capsys):
    rows = run_study(n_train=60, n_val=20, epochs=30, seed=0)
    out = capsys.readouterr().out
    assert [(r["model"], r["protocol"]) for r in rows] == [
        ("mean", "baseline"),
        ("QANN", "paper"),
        ("QANN", "standardised"),
        ("CANN", "paper"),
        ("CANN", "standardised"),
    ]
    assert "RMSE per target" in out and "val inertia" in out
    for row in rows[1:]:
        assert len(row["collapsed"]) == 2
        assert row["validation"].shape == (2,)


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--n-train", "0"], "--n-train must be >= 1, got 0"),
        (["--epochs", "-3"], "--epochs must be >= 1, got -3"),
        (["--noise-std", "-1"], "--noise-std must be >= 0, got -1.0"),
    ],
)
def test_bad_options_exit_2_naming_the_option(argv, match, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    assert match in capsys.readouterr().err


def test_python_dash_m_runs_the_study():
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "sklearn_qann",
            "--n-train",
            "40",
            "--n-val",
            "10",
            "--epochs",
            "20",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert "QANN   standardised" in result.stdout
