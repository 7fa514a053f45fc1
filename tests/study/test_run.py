"""run_study end to end: files, tables, figures, resume, refusal, fit health."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.study import StudyError, run_study
from sklearn_qann.study import _run as run_module
from sklearn_qann.study._trials import plan_data, plan_trials, run_task

TINY = dict(
    n_train=30,
    n_val=10,
    n_trials=3,
    epochs=40,
    n_particles=2,
    n_iterations=2,
    noise_mm=[0.0, 1.0],
    noise_trials=1,
    progress=False,
)
FIGURES = {
    "activations.png",
    "trajectories.png",
    "cost_curves_paper.png",
    "cost_curves_standardised.png",
    "predictions_paper.png",
    "predictions_standardised.png",
    "swarm.png",
    "trials.png",
    "noise_sweep.png",
}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("study") / "out"
    return out, run_study(out=out, **TINY)


def _files(folder):
    return {
        os.path.relpath(os.path.join(root, f), folder): open(
            os.path.join(root, f), "rb"
        ).read()
        for root, _, files in os.walk(folder)
        if "_work" not in root
        for f in files
    }


def test_tiny_study_writes_every_file_table_and_figure(tiny):
    out, result = tiny
    assert set(os.listdir(out / "figures")) == FIGURES
    assert sorted(os.listdir(out / "cv_results")) == [
        "paper_CANN.csv",
        "paper_QANN.csv",
        "standardised_CANN.csv",
        "standardised_QANN.csv",
    ]
    cv = pd.read_csv(out / "cv_results" / "paper_QANN.csv")
    assert len(cv) == 4 and {"iteration", "particle", "diverged"} <= set(cv.columns)

    trials = pd.read_csv(out / "trials.csv", keep_default_na=False, na_values=[""])
    # 2 protocols x 3 trials x 2 networks, twice (random and 50/21 splits),
    # then 2 noise levels x 1 trial x (QANN, CANN, least squares).
    assert len(trials) == 12 + 12 + 6
    assert set(trials.split) == {"30/10 random", "50/21", "noise"}
    random = trials[trials.split == "30/10 random"]
    pairs = random.groupby(["protocol", "trial"]).seed.nunique()
    assert (pairs == 1).all()  # QANN and CANN of a trial share the seed
    assert random.groupby("protocol").trial.nunique().tolist() == [3, 3]
    for col in (
        "val_rmse_mass",
        "train_rmse_inertia_epoch_40",
        "epochs_to_r2_99_mass",
        "diverged",
        "collapsed_inertia",
        "mean_val_rmse_inertia",
    ):
        assert col in trials.columns
    assert set(trials[trials.split == "noise"].network) == {"QANN", "CANN", "LS"}

    config = json.loads((out / "config.json").read_text())
    assert config["settings"]["n_trials"] == 3
    assert config["environment"]["versions"]["scikit-learn"]
    seeds = random.groupby("trial").seed.first().tolist()
    assert config["seeds"]["trials"] == seeds and len(set(seeds)) == 3

    md = (out / "report.md").read_text()
    for heading in (
        "## Verdict",
        "Table 3 analogue",
        "Table 4 analogue: paper protocol",
        "Table 4 analogue: standardised protocol",
        "Sensor noise",
        "QANN against CANN over the trials",
        "Fit health",
    ):
        assert heading in md
    assert "0.009149" in md and "0.0195" in md and "mean predictor" in md
    assert md.count("](figures/") == len(FIGURES)
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(FIGURES)
    assert 'src="figures/' not in html  # self-contained

    assert len(result.verdicts) == 8  # 2 splits x 2 protocols x 2 targets
    assert all(
        ("is better" in v) or ("no significant difference" in v)
        for v in result.verdicts
    )


def test_rerun_skips_finished_work_and_writes_identical_files(tiny, monkeypatch):
    out, _ = tiny
    before = _files(out)

    def boom(*args, **kwargs):
        raise AssertionError("a finished trial was refitted")

    monkeypatch.setattr(run_module, "run_task", boom)
    run_study(out=out, **TINY)
    assert _files(out) == before


def test_another_configuration_is_refused_unless_fresh(tiny, tmp_path):
    out, _ = tiny
    before = _files(out)
    with pytest.raises(
        StudyError, match=r"holds another study \(different n_trials\).*--fresh"
    ):
        run_study(out=out, **{**TINY, "n_trials": 2})
    assert _files(out) == before

    other = tmp_path / "other"
    run_study(out=other, **{**TINY, "n_trials": 2, "protocols": "standardised"})
    result = run_study(
        out=other, fresh=True, **{**TINY, "n_trials": 2, "noise_mm": [0]}
    )
    assert set(result.trials.protocol) == {"paper", "standardised", "-"}
    assert json.loads((other / "config.json").read_text())["settings"]["noise_mm"] == [
        0.0
    ]


def test_an_output_path_that_is_a_file_is_refused_and_nothing_written(tmp_path):
    target = tmp_path / "taken"
    target.write_text("x")
    with pytest.raises(StudyError, match=r"out: .*taken' is a file"):
        run_study(out=target, **TINY)
    with pytest.raises(StudyError, match=r"out: .*taken' is a file"):
        run_study(out=target / "below", **TINY)
    assert sorted(os.listdir(tmp_path)) == ["taken"]


def test_diverging_fits_under_the_paper_protocol_are_recorded():
    settings = {
        "n_train": 20,
        "n_val": 10,
        "n_trials": 1,
        "epochs": 300,
        "seed": 0,
        "protocols": ["paper"],
        "noise_mm": [0.0],
        "noise_trials": 1,
    }
    data = plan_data(settings)
    tuned = {
        ("paper", "QANN"): {"learning_rate_init": 5.0},
        ("paper", "CANN"): {"learning_rate_init": 5.0},
    }
    tasks = [t for t in plan_trials(settings, data, tuned) if t["kind"] == "random"]
    rows = [run_task(t)["rows"][0] for t in tasks]
    assert len(rows) == 2
    for row in rows:
        assert row["error"] or row["diverged"] or row["collapsed_mass"], row
        assert row["learning_rate_init"] == 5.0


KILL_SETTINGS = dict(
    TINY,
    n_trials=8,
    epochs=400,
    n_iterations=1,
    noise_mm=[0.0],
    protocols="standardised",
    n_jobs=1,
)
_SCRIPT = """
import json, sys
from sklearn_qann.study import run_study
run_study(out=sys.argv[1], **json.loads(sys.argv[2]))
"""


def test_a_killed_study_resumes_to_identical_trials(tmp_path):
    settings = KILL_SETTINGS
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-c", _SCRIPT, str(killed), json.dumps(settings)]
    )
    records = killed / "_work" / "records"
    deadline = time.monotonic() + 240
    try:
        while time.monotonic() < deadline:
            done = list(records.glob("random_*.json")) if records.exists() else []
            if len(done) >= 3:
                break
            if proc.poll() is not None:
                pytest.fail("the study finished before it could be killed")
            time.sleep(0.05)
        else:
            pytest.fail("no trial finished in time")
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert not (killed / "trials.csv").exists()
    n_done = len(list(records.glob("*.json")))
    run_study(out=killed, **settings)
    assert len(list(records.glob("*.json"))) > n_done

    clean = tmp_path / "clean"
    run_study(out=clean, **settings)
    assert (killed / "trials.csv").read_bytes() == (clean / "trials.csv").read_bytes()
    a = pd.read_csv(clean / "trials.csv")
    assert np.isfinite(a.val_rmse_mass).all()


def test_scheduler_runs_the_fits_on_a_dask_cluster_with_the_same_results(
    tiny, tmp_path
):
    import distributed  # the test extra installs dask[distributed]

    out, _ = tiny
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        run_study(out=tmp_path / "dask", scheduler=cluster.scheduler_address, **TINY)
    assert (tmp_path / "dask" / "trials.csv").read_bytes() == (
        out / "trials.csv"
    ).read_bytes()
