"""Small hand-made study results: the rows of trials.csv, searches, records.

Every number is chosen so that a test knows what each table, finding and
section must say: on the main randomised split every fit learns, QANN is
better on mass and CANN on inertia; at the second swarm seed the paper
protocol's QANN learns mass in only two trials of four (a two-way outcome,
the verdict turns to "no difference"), the standardised protocol's verdicts
stay; at the paper's Table 3 rates (paper protocol) neither network learns
inertia and mass shows no difference; the learning curve crosses on mass
only; the mismatch ruins the nominal-trained networks and randomised
training recovers most of it.
"""

import math

import pandas as pd
import pytest

from sklearn_qann.study._config import make_settings
from sklearn_qann.study._results import StudyResults, with_learned
from sklearn_qann.study._tasks import search_keys
from sklearn_qann.study._trials import epoch_checkpoints

SETTINGS = {
    "n_train": 40,
    "n_val": 10,
    "n_trials": 4,
    "epochs": 10,
    "noise_mm": [0.0, 1.0],
    "noise_trials": 2,
    "robustness_robots": [40, 10],
    "robustness_trials": 2,
    "learning_sizes": [10, 20, 40],
    "learning_trials": 3,
}
#: The main randomised split's label at SETTINGS.
MAIN = "40/10 random"
#: Validation RMSE (mass, inertia) of trial j over the randomised splits.
RANDOM_VAL = {
    "QANN": lambda j: (0.1 + 0.01 * j, 0.02 + 0.0006 * j),
    "CANN": lambda j: (0.5 + 0.02 * j, 0.01 + 0.0005 * j),
}
#: The second swarm seed's paper-protocol QANN: it learns mass in trials 0
#: and 1 only (a fit learned when its RMSE is at most FLOOR / sqrt(2)).
SEED1_PAPER_QANN_MASS = (0.1, 0.11, 3.5, 3.6)
#: The paper's Table 3 rates (paper protocol): mass with no mean difference,
#: inertia learned by neither network.
TABLE3_VAL = {
    "QANN": lambda j: (0.3 + 0.01 * j, 0.04 + 0.001 * j),
    "CANN": lambda j: (0.3 + 0.01 * ((j + 1) % 4), 0.045 + 0.001 * j),
}
#: The learning curve below n_train, mean validation RMSE (mass, inertia):
#: QANN worse on mass at 10 and 20 robots (better at 40), worse on inertia
#: everywhere.
LEARNING_VAL = {
    ("QANN", 10): (2.0, 0.05),
    ("CANN", 10): (1.0, 0.02),
    ("QANN", 20): (1.0, 0.04),
    ("CANN", 20): (0.9, 0.015),
}
#: Robustness: mean validation RMSE (mass, inertia) per feature set and
#: condition (training robots, test robots), the same for both networks.
ROBUSTNESS_VAL = {
    ("paper", "nominal", "nominal"): (0.01, 0.001),
    ("paper", "nominal", "mismatched"): (5.0, 0.1),
    ("paper", "randomised", "mismatched"): (0.5, 0.01),
    ("rich", "nominal", "nominal"): (0.005, 0.0005),
    ("rich", "nominal", "mismatched"): (1.0, 0.02),
    ("rich", "randomised", "mismatched"): (0.05, 0.002),
}
FLOOR = {"mass": 4.3, "inertia": 0.043}


def _fit_row(
    split, protocol, network, trial, n_train, n_val, mass, inertia, swarm_seed=0
):
    row = {
        "split": split,
        "protocol": protocol,
        "network": network,
        "trial": trial,
        "seed": 1000 + trial,
        "noise_mm": 0.0,
        "swarm_seed": swarm_seed,
        "n_train": n_train,
        "n_val": n_val,
        "mean_val_rmse_mass": FLOOR["mass"],
        "mean_val_rmse_inertia": FLOOR["inertia"],
        "error": "",
        "n_iter": 10,
        "diverged": False,
        "collapsed_mass": False,
        # CANN's inertia output collapses in trial 0.
        "collapsed_inertia": network == "CANN" and trial == 0,
    }
    for t, val in (("mass", mass), ("inertia", inertia)):
        train = 0.05 if network == "QANN" else 0.08
        row[f"train_rmse_{t}"] = train
        row[f"val_rmse_{t}"] = val
        for e in epoch_checkpoints(SETTINGS["epochs"]):
            row[f"train_rmse_{t}_epoch_{e}"] = train * 10 / e
        # QANN reaches R^2 0.99 on mass in 3 epochs, CANN in 6; neither
        # on inertia.
        reached = 3 if network == "QANN" else 6
        row[f"epochs_to_r2_99_{t}"] = reached if t == "mass" else math.nan
    return row


def _noise_rows():
    rows = []
    for noise in SETTINGS["noise_mm"]:
        for trial in range(SETTINGS["noise_trials"]):
            for network in ("QANN", "CANN"):
                row = _fit_row(
                    "noise", "standardised", network, trial, 40, 10, 0.1, 0.01
                )
                row["noise_mm"] = noise
                rows.append(row)
            for network, forces in (("LS", "true"), ("LS-cmd", "commands")):
                rows.append(
                    {
                        "split": "noise",
                        "protocol": "-",
                        "network": network,
                        "trial": trial,
                        "seed": 1000 + trial,
                        "noise_mm": noise,
                        "swarm_seed": 0,
                        "n_train": 0,
                        "n_val": 10,
                        "error": "",
                        "window_length": 7 if noise == 0 else 41,
                        "forces": forces,
                        "val_rmse_mass": 0.001 * (1 + noise),
                        "mean_val_rmse_mass": FLOOR["mass"],
                        "val_rmse_inertia": 0.0001 * (1 + noise),
                        "mean_val_rmse_inertia": FLOOR["inertia"],
                    }
                )
    return rows


def _robustness_rows():
    rows = []
    for trial in range(SETTINGS["robustness_trials"]):
        for (features, training, test), (mass, inertia) in ROBUSTNESS_VAL.items():
            for network in ("QANN", "CANN"):
                row = _fit_row(
                    "robustness", "standardised", network, trial, 40, 10, 0, 0
                )
                row.update(
                    features=features,
                    n_features=20 if features == "paper" else 120,
                    training=training,
                    test_robots=test,
                    collapsed_inertia=False,
                    # The two trials straddle the mean by 10 %.
                    val_rmse_mass=mass * (0.9 if trial == 0 else 1.1),
                    val_rmse_inertia=inertia * (0.9 if trial == 0 else 1.1),
                    val_bias_mass=mass / 10,
                    val_bias_inertia=-inertia / 10,
                )
                rows.append(row)
    return rows


def _random_rows():
    """The randomised splits: each swarm seed's, then the Table 3 rates'."""
    rows = []
    for seed, split in ((0, MAIN), (1, f"{MAIN}, swarm seed 1")):
        for protocol in ("paper", "standardised"):
            for trial in range(SETTINGS["n_trials"]):
                for network in ("QANN", "CANN"):
                    mass, inertia = RANDOM_VAL[network](trial)
                    if (seed, protocol, network) == (1, "paper", "QANN"):
                        mass = SEED1_PAPER_QANN_MASS[trial]
                    rows.append(
                        _fit_row(
                            split,
                            protocol,
                            network,
                            trial,
                            40,
                            10,
                            mass,
                            inertia,
                            swarm_seed=seed,
                        )
                    )
    for trial in range(SETTINGS["n_trials"]):
        for network in ("QANN", "CANN"):
            mass, inertia = TABLE3_VAL[network](trial)
            row = _fit_row(
                f"{MAIN}, Table 3 rates",
                "paper",
                network,
                trial,
                40,
                10,
                mass,
                inertia,
                swarm_seed=math.nan,
            )
            if network == "CANN" and trial == 3:
                row["n_iter"] = 7  # ran short of its 10 epochs
            rows.append(row)
    return rows


def make_trials():
    """The rows of a small study's trials.csv, in its order."""
    rows = _random_rows()
    for protocol in ("paper", "standardised"):
        for trial in range(SETTINGS["n_trials"]):
            for network in ("QANN", "CANN"):
                # The grid split: no difference (QANN wins half the trials).
                mass = 0.2 + (0.01 if (trial + (network == "QANN")) % 2 else 0)
                rows.append(
                    _fit_row("50/21", protocol, network, trial, 50, 21, mass, 0.02)
                )
    rows += _noise_rows()
    rows += _robustness_rows()
    for protocol in ("paper", "standardised"):
        for size in (10, 20):
            for trial in range(SETTINGS["learning_trials"]):
                for network in ("QANN", "CANN"):
                    mass, inertia = LEARNING_VAL[(network, size)]
                    rows.append(
                        _fit_row(
                            "learning",
                            protocol,
                            network,
                            trial,
                            size,
                            10,
                            mass * (1 + 0.01 * trial),
                            inertia * (1 + 0.01 * trial),
                        )
                    )
    return with_learned(pd.DataFrame(rows))


def search_record(key, best_value, n_collapsed=1):
    """A search's record as :func:`~sklearn_qann.study._search.run_search` saves it."""
    param = "learning_rate_init" if key.protocol == "paper" else "alpha"
    return {
        "key": key.record_key,
        "protocol": key.protocol,
        "network": key.network,
        "splits": key.splits,
        "swarm_seed": key.seed,
        "size": key.size,
        "dtype": "float32" if key.protocol == "paper" else "float64",
        "param": param,
        "best_value": best_value,
        "best_score": -0.25,
        "convergence_curve": [-0.5, -0.3, -0.25],
        "n_steps": 3,
        "stopped_early": False,
        "values": [best_value, 2 * best_value, 3 * best_value, 4 * best_value],
        "scores": [-0.25, -0.3, -0.4, -0.5],
        "n_diverged": 0,
        "n_collapsed": n_collapsed,
        "cv_results": {"columns": [], "index": [], "data": []},
        "seconds": 10.0,
    }


#: The first swarm seed's values: learning rates, then the L2 penalties
#: (1e-3 of them); the second seed's are twice these.
SEARCH_VALUES = {"QANN": 0.01, "CANN": 0.005}


def search_value(key):
    """The tuned value of search ``key`` in :func:`make_searches`."""
    value = SEARCH_VALUES[key.network] * (1 if key.protocol == "paper" else 1e-3)
    value *= 1 + key.seed
    if key.size:  # the penalty tuned on the first key.size tuning robots
        value *= 100 / key.size
    return value


def make_searches():
    """Every search of the small study, in the order they ran: both swarm
    seeds, then the standardised penalty at each tuned size (no multi-split
    fitness)."""
    keys = search_keys(make_settings("quick", SETTINGS))
    return {key: search_record(key, search_value(key)) for key in keys}


FIGURES = (
    "qann_outcomes",
    "activations",
    "trajectories",
    "cost_paper",
    "predictions_paper",
    "residuals_paper",
    "cost_standardised",
    "predictions_standardised",
    "residuals_standardised",
    "swarm",
    "trials",
    "noise",
    "learning",
    "robustness",
)
RECORDS = [
    {"key": "random_paper_QANN_noise0_trial000", "rows": [], "seconds": 1.5},
    {
        "key": "robustness_paper_standardised_QANN+CANN_noise0_trial000",
        "rows": [],
        "seconds": 2.25,
    },
    {
        "key": "robustness_rich_standardised_QANN+CANN_noise0_trial000",
        "rows": [],
        "seconds": 4.0,
    },
]
INVOCATIONS = [
    {
        "started": "2025-01-02T03:04:05Z",
        "commit": "0123456789abcdef+dirty",
        "search_splits": 0,
        "n_jobs": -1,
        "cpu_count": 2,
        "wall_seconds": 150.0,
        "phases": {"simulate the robots": 1.25, "trials (3 tasks)": 100.04},
    }
]


@pytest.fixture
def study_settings():
    return make_settings("quick", SETTINGS)


@pytest.fixture
def study_trials():
    return make_trials()


@pytest.fixture
def study_searches():
    return make_searches()


@pytest.fixture(scope="session")
def study_results():
    """The results of the small study (its bootstraps take a second: once)."""
    figures = {name: f"/elsewhere/figures/{name}.png" for name in FIGURES}
    return StudyResults.collect(
        make_settings("quick", SETTINGS),
        make_searches(),
        make_trials(),
        RECORDS,
        figures,
        INVOCATIONS,
    )
