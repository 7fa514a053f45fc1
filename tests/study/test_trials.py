"""The study's robots, its trial plan and the fit runner's rows."""

import numpy as np
import pytest

from sklearn_qann.robot import simulate, smoothing_window
from sklearn_qann.study._config import PRESETS, make_settings
from sklearn_qann.study._tasks import SearchKey
from sklearn_qann.study._trials import (
    StudyData,
    draw_parameters,
    epoch_checkpoints,
    network_row,
    plan_trials,
    run_fit,
)

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")


def test_draw_parameters_draws_as_the_study_always_has():
    # Mass then inertia, each uniform on the paper's range, from one stream.
    rng = np.random.default_rng(5)
    expected = np.column_stack(
        [rng.uniform(5.0, 20.0, size=40), rng.uniform(0.1, 0.25, size=40)]
    )
    np.testing.assert_array_equal(draw_parameters(40, 5), expected)
    # A Generator is drawn from as it is: two tables, one stream.
    rng, again = np.random.default_rng(9), np.random.default_rng(9)
    first, second = draw_parameters(3, rng), draw_parameters(3, rng)
    stream = [again.uniform(lo, hi, 3) for lo, hi in [(5.0, 20.0), (0.1, 0.25)] * 2]
    np.testing.assert_array_equal(first, np.column_stack(stream[:2]))
    np.testing.assert_array_equal(second, np.column_stack(stream[2:]))


def _old_least_squares_window(noise_mm):
    """The study's Savitzky-Golay rule before robot.smoothing_window."""
    if noise_mm == 0:
        return 7, 6
    if noise_mm <= 0.3:
        return 21, 5
    if noise_mm <= 2.5:
        return 41, 5
    return 81, 5


@pytest.mark.parametrize(
    "noise_mm",
    sorted({n for p in PRESETS.values() for n in p["noise_mm"]} | {0.3, 2.5, 2.6}),
)
def test_the_smoothing_window_is_the_studys_at_the_simulators_rate(noise_mm):
    dt = simulate([10.0], [0.2], noise_std=0.0).dt
    assert smoothing_window(noise_mm, 1 / dt) == _old_least_squares_window(noise_mm)


def test_epoch_checkpoints_scale_table_4():
    assert epoch_checkpoints(5000) == [1, 1000, 2000, 5000]
    assert epoch_checkpoints(10) == [1, 2, 4, 10]
    assert epoch_checkpoints(1) == [1]


def _data(n_train=8, n_val=4, n_trials=3):
    rng = np.random.default_rng(0)
    pool = draw_parameters(n_train + n_val, 0)
    splits = [
        (rng.permutation(n_train + n_val)[:n_train], np.arange(n_val))
        for _ in range(n_trials)
    ]
    grid = (np.ones((5, 2)), np.zeros((5, 20)), np.ones((3, 2)), np.zeros((3, 20)))
    return StudyData(
        tuning=pool[:n_train],
        pool=pool,
        F_pool=rng.normal(size=(n_train + n_val, 20)),
        splits=splits,
        grid=grid,
    )


def test_plan_trials_lays_out_every_kind_in_trials_csv_order():
    s = make_settings(
        "quick",
        {
            "n_train": 8,
            "n_val": 4,
            "n_trials": 3,
            "noise_mm": [0.0, 1.0],
            "noise_trials": 2,
            "learning_sizes": [4, 8],
            "learning_trials": 2,
            "search_splits": 2,
        },
    )
    tuned = {
        SearchKey("paper", "QANN"): {"learning_rate_init": 0.1},
        SearchKey("standardised", "CANN"): {"alpha": 0.01},
        SearchKey("paper", "QANN", 2): {"learning_rate_init": 0.2},
    }
    tasks = plan_trials(s, _data(), tuned)
    kinds = [t.kind for t in tasks]
    assert kinds == ["random"] * 15 + ["50/21"] * 12 + ["noise"] * 4 + ["learning"] * 8
    random = tasks[:12]
    assert [(t.protocol, t.trial, t.network) for t in random[:4]] == [
        ("paper", 0, "QANN"),
        ("paper", 0, "CANN"),
        ("paper", 1, "QANN"),
        ("paper", 1, "CANN"),
    ]
    assert [t.details for t in random] == [True, True, False, False, False, False] * 2
    assert random[0].params == {"learning_rate_init": 0.1} and random[1].params == {}
    assert random[7].params == {"alpha": 0.01}  # standardised, trial 0, CANN
    split = tasks[12:15]
    assert {t.split for t in split} == {"8/4 random, 2-split fitness"}
    assert [t.key for t in split] == [
        f"random-splits2_paper_QANN_noise0_trial00{j}" for j in range(3)
    ]
    assert not any(t.details for t in split)
    noise = tasks[27:31]
    assert [(t.noise_mm, t.trial) for t in noise] == [
        (0.0, 0),
        (0.0, 1),
        (1.0, 0),
        (1.0, 1),
    ]
    assert {t.protocol for t in noise} == {"standardised"}
    assert noise[0].params == {"QANN": {}, "CANN": {"alpha": 0.01}}
    assert noise[2].key == "noise_standardised_QANN+CANN+LS+LS-cmd_noise1_trial000"
    learning = tasks[31:]
    assert {t.key.split("_")[0] for t in learning} == {"learning4"}
    assert all(len(t.data["train"]) == 4 for t in learning)
    # One seed per trial whatever the kind.
    assert len({t.seed for t in tasks if t.trial == 1}) == 1
    assert len({t.key for t in tasks}) == len(tasks)


def test_the_fit_runner_writes_the_trials_csv_columns():
    s = make_settings("quick", {"n_train": 8, "n_val": 4, "n_trials": 1, "epochs": 5})
    random = [t for t in plan_trials(s, _data(n_trials=1), {}) if t.kind == "random"]
    task = random[1]  # paper protocol, trial 0, CANN
    rows, details = run_fit(task)
    (row,) = rows
    assert list(row)[:8] == [
        "split",
        "protocol",
        "network",
        "trial",
        "seed",
        "noise_mm",
        "n_train",
        "n_val",
    ]
    assert list(row)[8:15] == [
        "mean_val_rmse_mass",
        "mean_val_rmse_inertia",
        "error",
        "n_iter",
        "diverged",
        "collapsed_mass",
        "collapsed_inertia",
    ]
    epochs = [f"train_rmse_mass_epoch_{e}" for e in epoch_checkpoints(5)]
    assert list(row)[15:] == [
        "train_rmse_mass",
        "val_rmse_mass",
        *epochs,
        "epochs_to_r2_99_mass",
        "train_rmse_inertia",
        "val_rmse_inertia",
        *[e.replace("mass", "inertia") for e in epochs],
        "epochs_to_r2_99_inertia",
    ]
    assert row["network"] == "CANN" and row["n_train"] == 8 and row["error"] == ""
    assert details["status"]["max_iter"] == 5
    assert np.shape(details["rmse_curve"]) == (row["n_iter"], 2)


def test_a_fit_that_fails_is_a_row_with_its_error():
    s = make_settings("quick", {"n_train": 8, "n_val": 4, "n_trials": 1, "epochs": 5})
    task = plan_trials(s, _data(n_trials=1), {})[0]
    d = task.data
    row, details = network_row(
        task,
        "QANN",
        {"learning_rate_init": -1.0},
        d["train"],
        d["val"],
        d["F_train"],
        d["F_val"],
    )
    assert details is None and "learning_rate_init" in row["error"]
    assert row["learning_rate_init"] == -1.0 and "val_rmse_mass" not in row
