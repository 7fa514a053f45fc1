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

from sklearn_qann.study import StudyError, _execute, run_study
from sklearn_qann.study._config import make_settings
from sklearn_qann.study._execute import run_task
from sklearn_qann.study._robustness import CONDITIONS, plan_robustness
from sklearn_qann.study._tasks import SearchKey
from sklearn_qann.study._trials import plan_data, plan_trials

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
    "residuals_paper.png",
    "residuals_standardised.png",
    "learning_curve.png",
    "qann_outcomes.png",
    "cusp.png",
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
    # Two swarm seeds (the quick preset's); 30 tuning robots are too few
    # for a search at the 50/21 trials' 50.
    assert sorted(os.listdir(out / "cv_results")) == [
        "paper_CANN.csv",
        "paper_CANN_seed1.csv",
        "paper_QANN.csv",
        "paper_QANN_seed1.csv",
        "standardised_CANN.csv",
        "standardised_CANN_seed1.csv",
        "standardised_QANN.csv",
        "standardised_QANN_seed1.csv",
    ]
    cv = pd.read_csv(out / "cv_results" / "paper_QANN.csv")
    assert len(cv) == 4 and {"iteration", "particle", "diverged"} <= set(cv.columns)

    trials = pd.read_csv(out / "trials.csv", keep_default_na=False, na_values=[""])
    # 2 protocols x 3 trials x 2 networks per swarm seed (2) on the random
    # splits, the paper protocol's 3 x 2 at the Table 3 rates, the 50/21
    # trials (12), then 2 noise levels x 1 trial x (QANN, CANN, 2 least
    # squares), then 1 robustness trial x 2 feature sets x 2 networks x 3
    # conditions, then the learning curve: 2 protocols x 1 size below
    # n_train x 3 trials x 2.
    assert len(trials) == 24 + 6 + 12 + 8 + 12 + 12
    assert set(trials.split) == {
        "30/10 random",
        "30/10 random, swarm seed 1",
        "30/10 random, Table 3 rates",
        "50/21",
        "noise",
        "robustness",
        "learning",
    }
    paper = trials[trials.protocol == "paper"]
    # Every gradient-descent fit runs its epochs unless it diverges.
    assert ((paper.n_iter == 40) | paper.diverged.astype(bool)).all()
    learned = trials.dropna(subset=["val_rmse_mass"])
    r2 = 1 - (learned.val_rmse_mass / learned.mean_val_rmse_mass) ** 2
    assert (learned.learned_mass.astype(bool) == (r2 >= 0.5)).all()
    assert set(trials[trials.split == "30/10 random, swarm seed 1"].swarm_seed) == {1}
    assert trials[trials.split.str.endswith("Table 3 rates")].swarm_seed.isna().all()
    # The 50/21 trials each draw robots of their own.
    grid = trials[trials.split == "50/21"]
    assert (grid.n_train == 50).all() and (grid.n_val == 21).all()
    assert grid.groupby("trial").mean_val_rmse_mass.first().nunique() == 3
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
        "QANN against CANN where both learned",
        "## Summary",
        "Holm",
        "Fit health",
    ):
        assert heading in md
    # Table 3's learning rates exactly as published, not rounded.
    assert "| 0.0091494 |" in md and "| 0.0050233 |" in md
    assert "0.0195" in md and "mean predictor" in md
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

    # (2 swarm seeds + 50/21) x 2 protocols x 2 targets, and the Table 3
    # rates' 2 targets.
    assert len(result.verdicts) == 14
    kinds = ("better", "learns more often", "neither learned", "no difference")
    assert all(any(k in v for k in kinds) for v in result.verdicts)


def test_the_report_opens_with_one_compact_verdict_table(tiny):
    out, result = tiny
    md = (out / "report.md").read_text()
    verdict = md.split("## Verdict\n\n", 1)[1]
    lines = [line for line in verdict.splitlines() if line.startswith("| ")]
    assert lines[0] == (
        "| trials | target | verdict | learned QANN / CANN | McNemar p (Holm) "
        "| QANN - CANN where both learned [95 % CI] | p (Holm) "
        "| mean over every trial, QANN / CANN |"
    )
    rows = lines[1:][: len(result.comparisons)]  # the separator is "|---|"
    assert len(rows) == len(result.comparisons) == 14
    for row, c in zip(rows, result.comparisons):
        cells = row.strip("| ").split(" | ")
        assert cells[:3] == [
            f"{c['split']}, {c['protocol']}",
            c["target"],
            c["outcome"],
        ]
        s = c["success"]
        assert cells[3] == f"{s['k_a']} / {s['k_b']} of {s['n']}"
        assert cells[4] == f"{s['p']:.2g} ({s['p_holm']:.2g})"
        assert s["p_holm"] >= s["p"]
        # Neither learned: both networks learned in fewer than half the trials.
        neither = s["rate_a"] < 0.5 and s["rate_b"] < 0.5
        assert (c["outcome"] == "neither learned") == neither
        assert c["verdict"] in result.verdicts
    # The sentences follow the table, one per row.
    assert md.index(lines[0]) < md.index(result.verdicts[0])


def test_the_report_tests_the_papers_claims(tiny):
    out, _ = tiny
    md = (out / "report.md").read_text()
    section = md.split("## What this means for the paper's claims", 1)[1]
    section = section.split("\n## ", 1)[0]
    assert "| protocol | claim | paper | this study | status | test |" in section
    rows = [line for line in section.splitlines() if line.startswith("| paper |")]
    # Five claims of the conclusion, overfitting and the 50/21 configuration.
    assert len(rows) == 7
    assert any("CANN overfits" in row for row in rows)
    assert any("50/21" in row for row in rows)
    # The paper's own CANN inertia error against predicting the mean.
    assert (
        "| validation: 0.125 | 0.0433 | 2.887 | worse than predicting the mean |"
        in (section)
    )
    statuses = {row.split(" | ")[4] for row in rows}
    assert statuses <= {"reproduced", "not reproduced", "not testable here"}
    assert "0.0195 against 0.125 kg m^2 (-84.4 %)" in section


def test_the_learning_curve_reuses_the_randomised_trials_at_full_size(tiny):
    out, result = tiny
    from sklearn_qann.study._findings import learning_rows

    trials = result.trials
    rows = learning_rows(trials, result.settings)
    assert sorted(rows.n_train.unique()) == [25, 30]
    full = rows[rows.n_train == 30]
    assert set(full.split) == {"30/10 random"} and len(full) == 12
    # Size 25: the first 25 of trial j's training robots, its validation set.
    part = rows[rows.n_train == 25]
    assert part.groupby(["protocol", "network"]).trial.nunique().eq(3).all()
    assert len(result.learning_comparisons) == 2 * 2 * 2  # protocols x sizes x targets
    # 25 of a 40-robot pool overlap: the corrected test; the figure's
    # intervals are the table's.
    assert {c["conditional"]["design"] for c in result.learning_comparisons} == {
        "overlapping"
    }
    assert len(result.learning) == 4  # protocols x targets
    md = (out / "report.md").read_text()
    assert "## Where the two networks cross: the learning curve" in md
    for sentence in result.learning:
        assert sentence in md


def test_the_first_trials_do_not_depend_on_the_number_of_trials(tiny, tmp_path):
    out, result = tiny
    fewer = run_study(out=tmp_path / "two", **{**TINY, "n_trials": 2})
    keys = ["split", "protocol", "network", "trial", "noise_mm"]
    for split in ("30/10 random", "30/10 random, Table 3 rates", "50/21"):
        a = result.trials[(result.trials.split == split) & (result.trials.trial < 2)]
        b = fewer.trials[fewer.trials.split == split]
        a, b = (x.sort_values(keys).reset_index(drop=True) for x in (a, b))
        pd.testing.assert_frame_equal(
            a.dropna(axis=1, how="all"), b.dropna(axis=1, how="all")
        )


def test_the_compute_log_times_every_phase(tiny):
    out, _ = tiny
    log = json.loads((out / "compute.json").read_text())
    (inv,) = log["invocations"]
    assert inv["wall_seconds"] > 0 and inv["cpu_count"] == os.cpu_count()
    phases = set(inv["phases"])
    assert {"simulate the robots", "search paper QANN", "search standardised CANN"} <= (
        phases
    )
    assert any(p.startswith("trials (") for p in phases)
    md = (out / "report.md").read_text()
    assert f"- wall time: {inv['wall_seconds']:.0f} s (" in md
    assert "| invocation | started (UTC) | commit | phase | wall [s] |" in md


def test_a_multi_split_fitness_adds_its_section_to_a_finished_folder(tiny, tmp_path):
    out, result = tiny
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    before = pd.read_csv(copy / "trials.csv")
    more = run_study(out=copy, **{**TINY, "search_splits": 2})
    # Nothing that was there changes; the new search and its trials are added.
    label = "30/10 random, 2-split fitness"
    after = pd.read_csv(copy / "trials.csv")
    pd.testing.assert_frame_equal(
        after[after.split != label].dropna(axis=1, how="all").reset_index(drop=True),
        before.dropna(axis=1, how="all"),
    )
    added = more.trials[more.trials.split == label]
    assert len(added) == 3 * 2 and set(added.protocol) == {"paper"}
    split_searches = {k.network: s for k, s in more.searches.items() if k.splits > 1}
    assert set(split_searches) == {"QANN", "CANN"}
    assert (copy / "cv_results" / "paper_QANN_splits2.csv").exists()
    record = more.searches[SearchKey("paper", "QANN", 2)]
    assert record["splits"] == 2 and record is split_searches["QANN"]
    cv = pd.read_csv(copy / "cv_results" / "paper_QANN_splits2.csv")
    assert {"split0_test_score", "split1_test_score"} <= set(cv.columns)
    md = (copy / "report.md").read_text()
    section = md.split("## What the verdict depends on", 1)[1].split("\n## ")[0]
    assert section.count("| swarm over 2 splits |") == 2
    # 2 protocols x 2 networks, and the header of the verdicts per seed.
    assert section.count("| swarm seed 0 |") == 4 + 1
    assert section.count("| the paper's Table 3 |") == 2
    log = json.loads((copy / "compute.json").read_text())
    assert [i["search_splits"] for i in log["invocations"]] == [0, 2]
    assert "(with the 2-split fitness)" in md


def test_every_swarm_stops_when_converged_or_runs_all_steps(tmp_path):
    common = {
        **TINY,
        "n_trials": 1,
        "n_iterations": 6,
        "swarm_seeds": 1,
        "robustness_trials": 0,
        "learning_trials": 0,
    }
    stopped = run_study(
        out=tmp_path / "stop",
        # No step improves that much: every swarm stops at once.
        **{**common, "swarm_patience": 2, "swarm_tol": 10.0},
    )
    for key, record in stopped.searches.items():
        assert record["n_steps"] == 3 and record["stopped_early"], key
    for network in ("QANN", "CANN"):
        paper = stopped.searches[SearchKey("paper", network)]
        ours = stopped.searches[SearchKey("standardised", network)]
        # The paper's gd swarm trains in float32; L-BFGS keeps float64.
        assert paper["dtype"] == "float32" and ours["dtype"] == "float64"
    every = run_study(
        out=tmp_path / "every",
        **{**common, "swarm_patience": 0, "protocols": "paper"},
    )
    for key, record in every.searches.items():
        assert record["n_steps"] == 6 and not record["stopped_early"], key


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
    assert "| robustness, standardised | CANN | 0 | 4 | 0 | - |" in health  # 4 fits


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
        assert task.kind == "robustness", "a finished trial was refitted"
        return run_task(task)

    lines = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_execute, "run_task", only_robustness)
        run_study(out=old, echo=lines.append, **{**TINY, "progress": True})
    for name in ("trials.csv", "config.json"):
        assert (old / name).read_bytes() == (out / name).read_bytes(), name
    assert "Robustness to constants the identifier does not know:" in "\n".join(lines)
    assert any(line.startswith("Paper features: trained on nominal") for line in lines)


def test_randomised_training_is_robust_to_the_mismatch_as_physics_says():
    settings = make_settings(
        "quick",
        {"robustness_robots": [60, 30], "robustness_trials": 1, "epochs": 200},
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

    monkeypatch.setattr(_execute, "run_task", boom)
    run_study(out=out, **TINY)
    assert _files(out) == before


def test_another_configuration_is_refused_unless_fresh(tiny, tmp_path):
    out, _ = tiny
    before = _files(out)
    with pytest.raises(
        StudyError,
        match=r"holds another study \(different n_trials, learning_trials\).*--fresh",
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
    settings = make_settings(
        "quick",
        {
            "n_train": 20,
            "n_val": 10,
            "n_trials": 1,
            "epochs": 300,
            "protocols": ["paper"],
            "noise_mm": [0.0],
            "learning_sizes": [20],
            "learning_trials": 0,
        },
    )
    data = plan_data(settings)
    tuned = {
        SearchKey("paper", "QANN"): {"learning_rate_init": 5.0},
        SearchKey("paper", "CANN"): {"learning_rate_init": 5.0},
    }
    tasks = [
        t
        for t in plan_trials(settings, data, tuned)
        if t.split == settings.random_split()  # the tuned values' trials
    ]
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
    # The killed invocation's timed phases are kept beside the resumed one's.
    first, second = json.loads((killed / "compute.json").read_text())["invocations"]
    assert "search standardised QANN" in first["phases"]
    assert first["wall_seconds"] > 0
    assert not any(p.startswith("search") for p in second["phases"])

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
