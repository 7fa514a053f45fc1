"""The study's robots, its trial plan and the fit runner's rows."""

import numpy as np
import pytest

from sklearn_qann.robot import simulate, smoothing_window
from sklearn_qann.study._config import PRESETS, make_settings
from sklearn_qann.study._settings import ROBOT_RANGES, TARGETS
from sklearn_qann.study._tasks import SearchKey, seed_of
from sklearn_qann.study._trials import (
    GRID_SHAPES,
    StudyData,
    draw_parameters,
    epoch_checkpoints,
    network_row,
    plan_data,
    plan_trials,
    run_fit,
    stratified_grid,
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


def _data(n_train=8, n_val=4, n_trials=3, grid=(50, 21)):
    rng = np.random.default_rng(0)
    pool = draw_parameters(n_train + n_val, 0)
    splits = [
        (rng.permutation(n_train + n_val)[:n_train], np.arange(n_val))
        for _ in range(n_trials)
    ]
    grids = [
        (draw_parameters(grid[0], 10 + j), draw_parameters(grid[1], 20 + j))
        for j in range(n_trials)
    ]
    return StudyData(
        tuning=pool[:n_train],
        pool=pool,
        F_pool=rng.normal(size=(n_train + n_val, 20)),
        splits=splits,
        grids=grids,
    )


def test_stratified_grid_puts_one_robot_in_each_cell():
    assert GRID_SHAPES == ((10, 5), (7, 3))
    low = np.array([ROBOT_RANGES[t][0] for t in TARGETS])
    high = np.array([ROBOT_RANGES[t][1] for t in TARGETS])
    for shape in GRID_SHAPES:
        P = stratified_grid(shape, np.random.default_rng(1))
        assert P.shape == (shape[0] * shape[1], 2)
        assert np.all(P >= low) and np.all(P < high)
        cells = np.floor((P - low) / (high - low) * np.asarray(shape)).astype(int)
        assert sorted(map(tuple, cells)) == [
            (i, j) for i in range(shape[0]) for j in range(shape[1])
        ]
    # Reproducible from its generator, and randomised within the cells.
    first = stratified_grid((10, 5), np.random.default_rng(7))
    np.testing.assert_array_equal(
        first, stratified_grid((10, 5), np.random.default_rng(7))
    )
    assert not np.allclose(first, stratified_grid((10, 5), np.random.default_rng(8)))


def test_plan_data_draws_a_grid_split_per_trial():
    s = make_settings("quick", {"n_train": 4, "n_val": 2, "n_trials": 2})
    data = plan_data(s)
    assert len(data.grids) == 2
    for j, (train, val) in enumerate(data.grids):
        assert train.shape == (50, 2) and val.shape == (21, 2)
        rng = np.random.default_rng(seed_of(0, "grid", j))
        np.testing.assert_array_equal(train, stratified_grid((10, 5), rng))
        np.testing.assert_array_equal(val, stratified_grid((7, 3), rng))
    assert not np.allclose(data.grids[0][0], data.grids[1][0])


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
    assert s.swarm_seeds == 2
    tuned = {
        SearchKey("paper", "QANN"): {"learning_rate_init": 0.1},
        SearchKey("standardised", "CANN"): {"alpha": 0.01},
        SearchKey("paper", "QANN", 2): {"learning_rate_init": 0.2},
        SearchKey("paper", "QANN", seed=1): {"learning_rate_init": 0.3},
        SearchKey("standardised", "CANN", size=4): {"alpha": 0.5},
        SearchKey("standardised", "QANN", size=50): {"alpha": 0.7},
    }
    data = _data()
    tasks = plan_trials(s, data, tuned)
    kinds = [t.kind for t in tasks]
    # 2 seeds x 2 protocols x 3 trials x 2 networks, the 2-split fitness's
    # 3, the Table 3 rates' 3 x 2; 2 protocols x 3 trials x 2 networks; 2
    # levels x 2 trials; 2 protocols x size 4 x 2 trials x 2 networks.
    assert kinds == ["random"] * 33 + ["50/21"] * 12 + ["noise"] * 4 + ["learning"] * 8
    random = tasks[:12]
    assert {t.split for t in random} == {"8/4 random"}
    assert [(t.protocol, t.trial, t.network) for t in random[:4]] == [
        ("paper", 0, "QANN"),
        ("paper", 0, "CANN"),
        ("paper", 1, "QANN"),
        ("paper", 1, "CANN"),
    ]
    # Trial 0 of each protocol and network keeps its details, and every
    # trial of the paper protocol's QANN (a learned and a failed one are
    # drawn).
    assert [t.details for t in random] == [True, True, True, False, True, False] + [
        True,
        True,
        False,
        False,
        False,
        False,
    ]
    assert random[0].params == {"learning_rate_init": 0.1} and random[1].params == {}
    assert random[7].params == {"alpha": 0.01}  # standardised, trial 0, CANN
    assert {t.swarm_seed for t in random} == {0}
    seed1 = tasks[12:24]
    assert {t.split for t in seed1} == {"8/4 random, swarm seed 1"}
    assert {t.swarm_seed for t in seed1} == {1} and not any(t.details for t in seed1)
    assert seed1[0].key == "random-seed1_paper_QANN_noise0_trial000"
    assert seed1[0].params == {"learning_rate_init": 0.3}
    assert seed1[1].params == {}  # no second-seed search of CANN: its defaults
    split = tasks[24:27]
    assert {t.split for t in split} == {"8/4 random, 2-split fitness"}
    assert [t.key for t in split] == [
        f"random-splits2_paper_QANN_noise0_trial00{j}" for j in range(3)
    ]
    assert not any(t.details for t in split)
    assert {t.params["learning_rate_init"] for t in split} == {0.2}
    # The paper's own learning rates: the networks' defaults, no swarm.
    table3 = tasks[27:33]
    assert {t.split for t in table3} == {"8/4 random, Table 3 rates"}
    assert {t.protocol for t in table3} == {"paper"}
    assert [t.network for t in table3] == ["QANN", "CANN"] * 3
    assert all(t.params == {} and t.swarm_seed is None for t in table3)
    assert table3[0].key == "random-table3_paper_QANN_noise0_trial000"
    assert not any(t.details for t in table3)
    # The 50/21 trials: each its own grid, simulated by its task; the
    # standardised penalty the size-50 search's where it ran.
    grid = tasks[33:45]
    assert {t.split for t in grid} == {"50/21"}
    assert grid[0].key == "50-21-stratified_paper_QANN_noise0_trial000"
    assert set(grid[2].data) == {"train", "val"}
    np.testing.assert_array_equal(grid[2].data["train"], data.grids[1][0])
    np.testing.assert_array_equal(grid[2].data["val"], data.grids[1][1])
    standardised = {t.network: t.params for t in grid[6:8]}
    assert standardised == {"QANN": {"alpha": 0.7}, "CANN": {"alpha": 0.01}}
    assert grid[0].params == {"learning_rate_init": 0.1}
    noise = tasks[45:49]
    assert [(t.noise_mm, t.trial) for t in noise] == [
        (0.0, 0),
        (0.0, 1),
        (1.0, 0),
        (1.0, 1),
    ]
    assert {t.protocol for t in noise} == {"standardised"}
    assert noise[0].params == {"QANN": {}, "CANN": {"alpha": 0.01}}
    # Least squares with its smoothing chosen from the log: its own records.
    assert noise[2].key == "noise-auto_standardised_QANN+CANN+LS+LS-cmd_noise1_trial000"
    learning = tasks[49:]
    assert {t.key.split("_")[0] for t in learning} == {"learning4"}
    assert all(len(t.data["train"]) == 4 for t in learning)
    # The penalty tuned at 4 robots where it ran, else the main search's.
    params = {(t.protocol, t.network): t.params for t in learning}
    assert params == {
        ("paper", "QANN"): {"learning_rate_init": 0.1},
        ("paper", "CANN"): {},
        ("standardised", "QANN"): {},
        ("standardised", "CANN"): {"alpha": 0.5},
    }
    # One seed per trial whatever the kind.
    assert len({t.seed for t in tasks if t.trial == 1}) == 1
    assert len({t.key for t in tasks}) == len(tasks)


def test_plan_trials_without_the_paper_protocol_has_no_table3_rates():
    s = make_settings(
        "quick",
        {"n_train": 8, "n_val": 4, "n_trials": 2, "protocols": "standardised"},
    )
    tasks = plan_trials(s, _data(n_trials=2), {})
    assert not any("Table 3" in t.split for t in tasks)
    # Trial 0 alone keeps its details (no paper-protocol QANN).
    assert [t.trial for t in tasks if t.details] == [0, 0]


def test_the_fit_runner_writes_the_trials_csv_columns():
    s = make_settings("quick", {"n_train": 8, "n_val": 4, "n_trials": 1, "epochs": 5})
    random = [t for t in plan_trials(s, _data(n_trials=1), {}) if t.kind == "random"]
    task = random[1]  # paper protocol, trial 0, CANN
    rows, details = run_fit(task)
    (row,) = rows
    assert list(row)[:9] == [
        "split",
        "protocol",
        "network",
        "trial",
        "seed",
        "noise_mm",
        "swarm_seed",
        "n_train",
        "n_val",
    ]
    assert list(row)[9:16] == [
        "mean_val_rmse_mass",
        "mean_val_rmse_inertia",
        "error",
        "n_iter",
        "diverged",
        "collapsed_mass",
        "collapsed_inertia",
    ]
    epochs = [f"train_rmse_mass_epoch_{e}" for e in epoch_checkpoints(5)]
    assert list(row)[16:] == [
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
    assert row["swarm_seed"] == 0
    assert details["status"]["max_iter"] == 5
    assert np.shape(details["rmse_curve"]) == (row["n_iter"], 2)


def test_the_fit_runner_simulates_a_50_21_trials_robots():
    s = make_settings("quick", {"n_train": 8, "n_val": 4, "n_trials": 1, "epochs": 5})
    tasks = plan_trials(s, _data(n_trials=1, grid=(5, 3)), {})
    task = next(t for t in tasks if t.kind == "50/21")
    assert "F_train" not in task.data  # only the robots travel
    (row,), details = run_fit(task)
    train, val = task.data["train"], task.data["val"]
    assert (row["split"], row["n_train"], row["n_val"]) == ("50/21", 5, 3)
    assert row["error"] == "" and np.isfinite(row["val_rmse_mass"])
    assert row["mean_val_rmse_mass"] == pytest.approx(
        np.sqrt(np.mean((val[:, 0] - train[:, 0].mean()) ** 2))
    )
    assert details is None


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


def test_least_squares_chooses_its_smoothing_from_the_log():
    from sklearn_qann.robot import identify_least_squares
    from sklearn_qann.study._tasks import Task
    from sklearn_qann.study._trials import _least_squares_rows, draw_parameters

    pool = draw_parameters(12, 0)
    task = Task(
        kind="noise",
        split="noise",
        protocol="standardised",
        network="QANN+CANN+LS+LS-cmd",
        trial=0,
        seed=3,
        noise_mm=1.0,
        epochs=10,
        params={},
        data={"pool": pool, "train_index": np.arange(8), "val_index": np.arange(8, 12)},
    )
    result = simulate(pool[:, 0], pool[:, 1], noise_std=1e-3, random_state=3)
    rows = _least_squares_rows(task, result)
    assert [r["network"] for r in rows] == ["LS", "LS-cmd"]
    for row in rows:
        forces = row["forces"]
        chosen = identify_least_squares(result, window_length="auto", forces=forces)
        chosen = chosen.smoothing
        # The window the log calls for, not the one of the known noise.
        assert row["window_length"] == chosen.window_length
        assert row["heading_window_length"] == chosen.heading_window_length
        assert row["noise_estimate_mm"] == pytest.approx(chosen.noise_mm)
    assert chosen.noise_mm == pytest.approx(1.0, rel=0.1)
