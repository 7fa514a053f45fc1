"""run_study end to end: files, tables, figures, resume, refusal, fit health."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.study import StudyError, run_study
from sklearn_qann.study import _run as run_module
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._robustness import CONDITIONS, plan_robustness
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
    robustness_robots=[30, 15],
    robustness_trials=1,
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
    "robustness.png",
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
    # then 2 noise levels x 1 trial x (QANN, CANN, 2 least squares), then
    # 1 robustness trial x 2 feature sets x 2 networks x 3 conditions.
    assert len(trials) == 12 + 12 + 8 + 12
    assert set(trials.split) == {"30/10 random", "50/21", "noise", "robustness"}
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
    noise = trials[trials.split == "noise"]
    assert set(noise.network) == {"QANN", "CANN", "LS", "LS-cmd"}
    ls = noise[noise.network.str.startswith("LS")]
    assert (
        ls.groupby("noise_mm").network.apply(sorted).tolist() == [["LS", "LS-cmd"]] * 2
    )
    assert set(zip(ls.network, ls.forces)) == {("LS", "true"), ("LS-cmd", "commands")}
    # The two routes share the window and both beat the mean predictor on mass.
    assert (ls.groupby("noise_mm").window_length.nunique() == 1).all()
    assert (ls.val_rmse_mass < ls.mean_val_rmse_mass).all()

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
        "Robustness: constants the identifier does not know",
        "QANN against CANN over the trials",
        "Fit health",
    ):
        assert heading in md
    assert "0.009149" in md and "0.0195" in md and "mean predictor" in md
    for method in ("least squares (true forces: oracle)", "least squares (logged"):
        assert md.count(method) >= 3  # the text and one table row per level
    assert "oracle no robot can run" in md
    table = md[md.index("| noise [mm] | method |") :].split("\n\n")[0]
    methods = [line.split(" | ")[1] for line in table.splitlines()[2:]]
    assert (
        methods
        == [
            "QANN",
            "CANN",
            "least squares (true forces: oracle)",
            "least squares (logged commands)",
        ]
        * 2
    )
    assert md.count("](figures/") == len(FIGURES)
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == len(FIGURES)
    assert 'src="figures/' not in html  # self-contained

    assert len(result.verdicts) == 8  # 2 splits x 2 protocols x 2 targets
    assert all(
        ("is better" in v) or ("no significant difference" in v)
        for v in result.verdicts
    )


def test_tiny_study_has_the_robustness_section(tiny):
    out, result = tiny
    trials = pd.read_csv(out / "trials.csv", keep_default_na=False, na_values=[""])
    rob = trials[trials.split == "robustness"]
    assert set(rob.protocol) == {"standardised"} and (rob.noise_mm == 0).all()
    assert (rob.n_train == 30).all() and (rob.n_val == 15).all()
    assert dict(zip(rob.features, rob.n_features)) == {"paper": 20, "rich": 120}
    for (_, network), sub in rob.groupby(["features", "network"]):
        assert list(zip(sub.training, sub.test_robots)) == list(CONDITIONS)
        assert sub.seed.nunique() == 1 and network in ("QANN", "CANN")
    for col in ("val_rmse_inertia", "val_bias_mass", "mean_val_rmse_inertia"):
        assert rob[col].notna().all(), col
    # The nominal-trained network's two rows are one fit.
    nominal = rob[rob.training == "nominal"].groupby(["features", "network"])
    assert (nominal.n_iter.nunique() == 1).all()
    assert (nominal.train_rmse_mass.nunique() == 1).all()

    md = (out / "report.md").read_text()
    section = md[md.index("## Robustness") :].split("\n## ")[0]
    assert "x U[0.8, 1.2]" in section and "x U[0.7, 1.3]" in section
    assert "noise-free" in section and "30 robots" in section
    header = "| features | trained on | tested on | network | mass RMSE [kg] |"
    table = section[section.index(header) :].split("\n\n")[0].splitlines()
    assert len(table) == 2 + 12
    assert table[2].startswith("| paper (20) | nominal robots | nominal robots | QANN")
    assert table[-1].startswith("| rich (120) | randomised robots | mismatched")
    assert len(result.robustness) == 4
    for sentence in result.robustness:
        assert f"- {sentence}" in section
    assert result.robustness[0].startswith(
        "Paper features: trained on nominal robots, QANN's validation RMSE"
    )
    assert "randomising the constants in training brings it to" in section
    assert result.robustness[1].startswith("Rich features (120): on mismatched")
    assert "](figures/robustness.png)" in section
    assert "of which the robustness section's 2 tasks" in md
    health = md[md.index("## Fit health") :]
    assert "| robustness | standardised | CANN | 0 | 4 |" in health  # 4 fits


def test_a_folder_from_before_the_robustness_section_resumes(tiny, tmp_path):
    out, _ = tiny
    old = tmp_path / "old"
    shutil.copytree(out, old)
    config = json.loads((old / "config.json").read_text())
    for name in ("robustness_robots", "robustness_trials"):
        del config["settings"][name]
    del config["seeds"]["robustness"]
    (old / "config.json").write_text(json.dumps(config))
    for record in (old / "_work" / "records").glob("robustness_*.json"):
        record.unlink()
    (old / "trials.csv").unlink()

    def only_robustness(task):
        assert task["kind"] == "robustness", "a finished trial was refitted"
        return run_task(task)

    lines = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(run_module, "run_task", only_robustness)
        run_study(out=old, echo=lines.append, **{**TINY, "progress": True})
    for name in ("trials.csv", "config.json"):
        assert (old / name).read_bytes() == (out / name).read_bytes(), name
    assert "Robustness to constants the identifier does not know:" in "\n".join(lines)
    assert any(line.startswith("Paper features: trained on nominal") for line in lines)


def test_randomised_training_is_robust_to_the_mismatch_as_physics_says():
    settings = make_settings(
        robustness_robots=[60, 30], robustness_trials=1, epochs=200, seed=0
    )
    rows = [
        row for task in plan_robustness(settings, {}) for row in run_task(task)["rows"]
    ]
    rmse = (
        pd.DataFrame(rows)
        .set_index(["features", "network", "training", "test_robots"])
        .sort_index()
    )
    for features in ("paper", "rich"):
        for network in ("QANN", "CANN"):
            r = rmse.loc[(features, network)]
            reference = r.loc[("nominal", "nominal")]
            nominal = r.loc[("nominal", "mismatched")]
            randomised = r.loc[("randomised", "mismatched")]
            # Unknown tyres and damping ruin the nominal-trained identifier...
            assert nominal.val_rmse_inertia > 10 * reference.val_rmse_inertia
            # ... and randomising them in training recovers most of it.
            assert nominal.val_rmse_inertia > 3 * randomised.val_rmse_inertia
            assert nominal.val_rmse_mass > 1.5 * randomised.val_rmse_mass
    for network in ("QANN", "CANN"):
        paper = rmse.loc[("paper", network, "nominal", "mismatched")]
        # On the paper's features it is worse than predicting the mean.
        assert paper.val_rmse_inertia > paper.mean_val_rmse_inertia
        # The rich features keep more of what tells inertia from the tyres.
        rich = rmse.loc[("rich", network, "randomised", "mismatched")]
        paper = rmse.loc[("paper", network, "randomised", "mismatched")]
        assert rich.val_rmse_inertia < paper.val_rmse_inertia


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
        out=other,
        fresh=True,
        **{**TINY, "n_trials": 2, "noise_mm": [0], "robustness_trials": 0},
    )
    assert set(result.trials.protocol) == {"paper", "standardised", "-"}
    # No robustness trials: no rows, section, sentences or figure.
    assert "robustness" not in set(result.trials.split) and not result.robustness
    assert "Robustness" not in (other / "report.md").read_text()
    assert not (other / "figures" / "robustness.png").exists()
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
    assert (a.split == "robustness").sum() == 12  # resumed like the others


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
