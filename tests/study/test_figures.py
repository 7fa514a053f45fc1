"""The study's figures: what each one marks, drawn from made-up results."""

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.study import _figures
from sklearn_qann.study._tasks import SearchKey


@pytest.fixture
def captured(monkeypatch):
    """The figures the functions draw, kept open instead of saved."""
    figures = []
    monkeypatch.setattr(_figures, "_save", lambda fig, path: figures.append(fig))
    yield figures
    _figures._plt().close("all")


def _details(curve, *, n_iter, diverged=False, collapsed=(False, False)):
    curve = np.asarray(curve, dtype=float)
    y = np.linspace(0, 1, 8)[:, None] * [15.0, 0.15] + [5.0, 0.1]
    return {
        "status": {
            "n_iter": n_iter,
            "max_iter": 50,
            "diverged": diverged,
            "collapsed": list(collapsed),
        },
        "rmse_curve": curve.tolist(),
        "train": y.tolist(),
        "pred_train": (y * 1.01).tolist(),
        "val": y.tolist(),
        "pred_val": (y * 0.99).tolist(),
    }


def test_cost_curves_mark_where_a_fit_diverged_collapsed_or_stopped(captured):
    q = np.column_stack([np.geomspace(4, 1, 30), np.geomspace(0.04, 0.01, 30)])
    q[12:] = np.inf  # the QANN diverged after epoch 12
    c = np.column_stack([np.full(50, 4.3), np.geomspace(0.05, 0.001, 50)])
    details = {
        "QANN": _details(q, n_iter=30, diverged=True),
        "CANN": _details(c, n_iter=50, collapsed=(True, False)),
    }
    _figures.cost_curves(details, "paper", "unused.png")
    (fig,) = captured
    mass, inertia = fig.axes
    labels = [t.get_text() for t in mass.get_legend().get_texts()]
    assert "QANN (diverged at epoch 12)" in labels
    assert "CANN (collapsed at epoch 50)" in labels
    # Both curves are drawn where they ran; QANN on top of CANN.
    lines = {ln.get_label(): ln for ln in mass.get_lines()}
    assert len(lines["QANN (diverged at epoch 12)"].get_xdata()) == 12
    assert (
        lines["QANN (diverged at epoch 12)"].get_zorder()
        > lines["CANN (collapsed at epoch 50)"].get_zorder()
    )
    # One marker per marked fate on the mass panel, at the end of its curve.
    offsets = np.vstack([c.get_offsets() for c in mass.collections])
    assert {tuple(np.round(o, 6)) for o in offsets} == {
        (12.0, round(q[11, 0], 6)),
        (50.0, 4.3),
    }
    inertia_labels = [t.get_text() for t in inertia.get_legend().get_texts()]
    assert "CANN" in inertia_labels  # learned inertia: no mark


def test_a_curve_with_no_finite_point_says_so(captured):
    details = {
        "QANN": _details(np.full((3, 2), np.nan), n_iter=1, diverged=True),
        "CANN": _details(np.ones((50, 2)), n_iter=50),
    }
    _figures.cost_curves(details, "paper", "unused.png")
    (fig,) = captured
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts == ["QANN: no finite training RMSE (diverged)"]


def test_residuals_plot_predicted_minus_actual(captured):
    y = _details(np.ones((5, 2)), n_iter=5)
    _figures.residuals({"QANN": y}, "standardised", "unused.png")
    (fig,) = captured
    ax = fig.axes[0]  # training, mass
    (points,) = ax.collections
    x, r = points.get_offsets().T
    np.testing.assert_allclose(r, 0.01 * x)
    assert ax.get_ylabel() == "predicted - actual [kg]"
    assert "RMSE" in ax.get_legend().get_texts()[0].get_text()


def test_cost_curves_show_both_networks_where_they_coincide(captured):
    curve = np.column_stack([np.geomspace(4, 1, 50), np.geomspace(0.04, 0.01, 50)])
    details = {
        "QANN": _details(curve, n_iter=50),
        "CANN": _details(curve, n_iter=50),
    }
    _figures.cost_curves(details, "paper", "unused.png")
    (fig,) = captured
    for ax in fig.axes:
        q, c = (
            next(ln for ln in ax.get_lines() if ln.get_label() == n)
            for n in ("QANN", "CANN")
        )
        # QANN on top, thin, dashed and marked; CANN wide underneath: the
        # same curve shows both.
        assert q.get_zorder() > c.get_zorder()
        assert q.get_marker() not in ("None", None, "")
        assert q.get_linestyle() != c.get_linestyle()
        assert c.get_linewidth() > 2 * q.get_linewidth()
        assert ax.get_xscale() == "log"
        assert ax.get_xlabel() == "epoch"
        assert "epoch" in ax.get_title()


def test_cost_curves_count_lbfgs_iterations_not_epochs(captured):
    q = np.column_stack([np.geomspace(4, 1, 30), np.geomspace(0.04, 0.01, 30)])
    q[12:] = np.inf
    details = {
        "QANN": _details(q, n_iter=30, diverged=True),
        "CANN": _details(np.ones((50, 2)), n_iter=50),
    }
    _figures.cost_curves(details, "standardised", "unused.png")
    (fig,) = captured
    for ax in fig.axes:
        assert ax.get_xlabel() == "L-BFGS iteration"
        assert "epoch" not in ax.get_title()
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert "QANN (diverged at iteration 12)" in labels


# -- one QANN trial that learned mass, one that did not ---------------------------
MAIN = "40/10 random"


def _outcome_trials(learned_mass):
    """Main-split rows of the paper protocol's QANN (trial k learned mass
    where ``learned_mass[k]``), their CANN, and rows that must be ignored."""
    rows = []
    for k, ok in enumerate(learned_mass):
        for network, val in (("QANN", 1.0 if ok else 4.0), ("CANN", 1.5)):
            rows.append(
                {
                    "split": MAIN,
                    "protocol": "paper",
                    "network": network,
                    "trial": k,
                    "val_rmse_mass": val,
                    "mean_val_rmse_mass": 4.0,
                    "val_rmse_inertia": 0.02,
                    "mean_val_rmse_inertia": 0.04,
                }
            )
    # Learned mass at trial 0, but elsewhere: never chosen.
    for split, protocol in (
        (f"{MAIN}, swarm seed 1", "paper"),
        (f"{MAIN}, Table 3 rates", "paper"),
        (MAIN, "standardised"),
    ):
        rows.append(
            {**rows[0], "split": split, "protocol": protocol, "val_rmse_mass": 0.1}
        )
    frame = pd.DataFrame(rows[::-1])  # not in trial order
    frame["learned_mass"] = (
        1 - (frame.val_rmse_mass / frame.mean_val_rmse_mass) ** 2 >= 0.5
    )
    return frame


def test_outcome_trials_are_the_lowest_learned_and_failed_numbers():
    trials = _outcome_trials([False, False, True, False, True, False])
    assert _figures.outcome_trials(trials) == (2, 0)
    # Only trials that kept details may be chosen.
    assert _figures.outcome_trials(trials, available=[1, 3, 4, 5]) == (4, 1)
    assert _figures.outcome_trials(trials, available={5: {}}) == (None, 5)
    # learned_mass is recomputed from the RMSE where the column is absent.
    assert _figures.outcome_trials(trials.drop(columns="learned_mass")) == (2, 0)
    assert _figures.outcome_trials(_outcome_trials([True, True])) == (0, None)


def _prediction_details(scale):
    y = np.linspace(0, 1, 8)[:, None] * [15.0, 0.15] + [5.0, 0.1]
    d = _details(np.ones((5, 2)), n_iter=5)
    d["pred_val"] = (y.mean(axis=0) + scale * (y - y.mean(axis=0))).tolist()
    return d


def test_qann_outcomes_draws_the_chosen_trials_and_their_cann(captured):
    trials = _outcome_trials([False, False, True])
    details = {
        "QANN": {k: _prediction_details(1.0 if k == 2 else 0.0) for k in range(3)},
        "CANN": {0: _prediction_details(0.9)},  # only trial 0's CANN kept
    }
    _figures.qann_outcomes(trials, details, "unused.png")
    (fig,) = captured
    axes = np.array(fig.axes[:4]).reshape(2, 2)
    titles = [[ax.get_title() for ax in row] for row in axes]
    # Row 0 the learned trial 2 (R^2 = 1 - (1/4)^2), row 1 the failed trial 0.
    assert titles[0][0] == "QANN trial 2 (learned mass): mass, validation R$^2$ 0.94"
    assert titles[1][0].startswith("QANN trial 0 (failed to learn mass): mass")
    assert titles[1][1].endswith("inertia, validation R$^2$ 0.75")
    # Trial 0's CANN drawn pale behind; trial 2's CANN said to be missing.
    labels = [t.get_text() for t in axes[1, 0].get_legend().get_texts()]
    assert labels[0].startswith("CANN") and labels[-1] == "ideal"
    pale = [c for c in axes[1, 0].collections if c.get_label().startswith("CANN")]
    assert pale and pale[0].get_alpha() < 0.5
    notes = [t.get_text() for t in axes[0, 0].texts]
    assert notes == ["CANN of trial 2: no predictions kept"]
    # QANN's points are its validation predictions.
    (q,) = [c for c in axes[0, 1].collections if c.get_label().startswith("QANN")]
    np.testing.assert_allclose(
        q.get_offsets()[:, 1], np.asarray(details["QANN"][2]["pred_val"])[:, 1]
    )


def test_qann_outcomes_says_when_no_trial_failed(captured):
    trials = _outcome_trials([True, True])
    details = {"QANN": {k: _prediction_details(1.0) for k in range(2)}}
    _figures.qann_outcomes(trials, details, "unused.png")
    (fig,) = captured
    assert fig.axes[0].get_title().startswith("QANN trial 0 (learned mass)")
    for ax in fig.axes[2:4]:
        assert [t.get_text() for t in ax.texts] == [
            "no QANN trial of the paper protocol failed to learn mass"
        ]


# -- swarm --------------------------------------------------------------------------
def _search(key, best):
    return {
        "param": "learning_rate_init" if key.protocol == "paper" else "alpha",
        "best_value": best,
        "convergence_curve": [-0.5, -0.3, -0.25],
        "values": [best, 2 * best, 3 * best],
        "scores": [-0.25, -0.3, -0.4],
        "n_steps": 3,
    }


def test_swarm_draws_one_row_of_panels_per_protocol_and_every_repeat(captured):
    keys = [
        SearchKey("paper", "QANN"),
        SearchKey("paper", "CANN"),
        SearchKey("paper", "QANN", seed=1),
        SearchKey("paper", "QANN", seed=2),
        SearchKey("standardised", "QANN"),
        SearchKey("standardised", "CANN"),
        SearchKey("standardised", "CANN", seed=1),
        # Neither drawn: another fitness and a search on a few robots.
        SearchKey("paper", "QANN", splits=3),
        SearchKey("standardised", "QANN", size=20),
    ]
    _figures.swarm({k: _search(k, 0.01) for k in keys}, "unused.png")
    (fig,) = captured
    (paper_converge, paper_particles), (std_converge, std_particles) = np.array(
        fig.axes
    ).reshape(2, 2)
    assert "paper" in paper_converge.get_title()
    assert "standardised" in std_converge.get_title()
    assert paper_particles.get_xlabel() == "learning rate"
    assert std_particles.get_xlabel() == "L2 penalty"
    assert "target units" in paper_converge.get_ylabel()
    assert "sd of the targets" in std_converge.get_ylabel()
    assert paper_converge.get_ylabel() == paper_particles.get_ylabel()
    assert [ln.get_label() for ln in paper_converge.get_lines()] == [
        "QANN, swarm seed 0",
        "CANN, swarm seed 0",
        "QANN, swarm seed 1",
        "QANN, swarm seed 2",
    ]
    assert len(std_converge.get_lines()) == 3
    assert len(std_particles.collections) == 3
    for ax in fig.axes:
        assert "alpha" not in ax.get_xlabel() + ax.get_ylabel()


def test_swarm_panels_keep_the_one_split_searches_on_all_robots():
    keys = [
        SearchKey("standardised", "QANN"),
        SearchKey("paper", "QANN", seed=1),
        SearchKey("paper", "QANN", splits=3),
        SearchKey("standardised", "QANN", size=20),
    ]
    panels = _figures.swarm_panels({k: {} for k in keys})
    assert list(panels) == ["paper", "standardised"]
    assert [k for k, _ in panels["paper"]] == [keys[1]]
    assert [k for k, _ in panels["standardised"]] == [keys[0]]


# -- trial distributions ------------------------------------------------------------
SPLIT_FLOORS = {
    MAIN: 4.3,
    f"{MAIN}, swarm seed 1": 4.3,
    f"{MAIN}, Table 3 rates": 4.1,
    "50/21": 3.0,
    "noise": 9.0,
}


def _split_trials():
    rows = []
    for split, floor in SPLIT_FLOORS.items():
        protocols = ("paper",) if "Table 3" in split else ("paper", "standardised")
        for protocol in protocols:
            for network in ("QANN", "CANN"):
                for trial in range(3):
                    rows.append(
                        {
                            "split": split,
                            "protocol": protocol,
                            "network": network,
                            "trial": trial,
                            "val_rmse_mass": 0.1 * (trial + 1),
                            "val_rmse_inertia": 0.01 * (trial + 1),
                            # Each trial's floor about the split's own.
                            "mean_val_rmse_mass": floor + 0.1 * (trial - 1),
                            "mean_val_rmse_inertia": floor / 100,
                        }
                    )
    return pd.DataFrame(rows)


def test_trial_distributions_draw_every_split_with_its_own_floor(captured):
    trials = _split_trials()
    _, groups = _figures.distribution_groups(trials)
    assert len(groups) == 14  # 4 splits x 2 protocols x 2 networks, less 2
    assert ("50/21", "standardised", "QANN") in groups
    assert (f"{MAIN}, Table 3 rates", "paper", "CANN") in groups
    assert not any(s == "noise" for s, _, _ in groups)
    _figures.trial_distributions(trials, "unused.png")
    (fig,) = captured
    mass = fig.axes[0]
    ticks = [t.get_text() for t in mass.get_xticklabels()]
    assert "50/21 grid\npaper" in ticks
    assert f"{MAIN}\nTable 3 rates\npaper" in ticks
    assert len(ticks) == 7
    floors = [c for c in mass.collections if c.get_label().startswith("mean predictor")]
    heights = sorted(
        round(float(seg[0][1]), 6) for c in floors for seg in c.get_segments()
    )
    assert heights == [3.0, 4.1, 4.3, 4.3]
    assert len(mass.patches) == 14  # one box per group


# -- learning curve -----------------------------------------------------------------
def _learning_rows():
    return pd.DataFrame(
        [
            {
                "protocol": p,
                "network": n,
                "n_train": size,
                "trial": j,
                "val_rmse_mass": 1.0 / size + j * 1e-3,
                "val_rmse_inertia": 0.01 / size,
                "mean_val_rmse_mass": 4.3,
                "mean_val_rmse_inertia": 0.043,
            }
            for p in ("paper", "standardised")
            for n in ("QANN", "CANN")
            for size in (25, 50, 100)
            for j in range(3)
        ]
    )


def _comparisons():
    out = []
    for p, sign in (("paper", 1.0), ("standardised", -1.0)):
        for size in (25, 50, 100):
            for t, scale in (("mass", 1.0), ("inertia", 0.01)):
                mean = sign * scale / size
                out.append(
                    {
                        "protocol": p,
                        "size": size,
                        "target": t,
                        "mean_diff": mean,
                        # An interval not centred on the mean, as a
                        # bootstrap's may be.
                        "ci_low": mean - 0.3 * scale / size,
                        "ci_high": mean + 0.1 * scale / size,
                        "n": 1 if (p, size) == ("standardised", 25) else 3,
                    }
                )
    return out


def test_learning_curve_draws_each_network_and_protocol(captured):
    _figures.learning_curve(_learning_rows(), _comparisons(), "unused.png")
    (fig,) = captured
    top = fig.axes[0]
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert set(labels) == {
        "CANN, paper",
        "CANN, standardised",
        "QANN, paper",
        "QANN, standardised",
        "mean predictor",
    }
    assert top.get_xscale() == "log"
    assert "sd" in top.get_title()


def test_learning_curve_differences_carry_the_tables_intervals(captured):
    comparisons = _comparisons()
    _figures.learning_curve(_learning_rows(), comparisons, "unused.png")
    (fig,) = captured
    for j, t in enumerate(("mass", "inertia")):
        ax = fig.axes[2 + j]  # the bottom row
        drawn = []
        for container in ax.containers:
            (bars,) = container.lines[2]
            drawn += [(seg[0][1], seg[1][1]) for seg in bars.get_segments()]
        expected = [
            (c["ci_low"], c["ci_high"])
            for c in comparisons
            if c["target"] == t and c["n"] >= 2
        ]
        assert len(drawn) == len(expected) == 5  # standardised at 25: one pair
        np.testing.assert_allclose(sorted(drawn), sorted(expected))
        means = np.concatenate(
            [
                ln.get_ydata()
                for ln in ax.get_lines()
                if ln.get_label() in ("paper protocol", "standardised protocol")
            ]
        )
        np.testing.assert_allclose(
            sorted(means),
            sorted(
                c["mean_diff"] for c in comparisons if c["target"] == t and c["n"] >= 2
            ),
        )
        assert "QANN - CANN" in ax.get_ylabel()


# -- every figure of a study --------------------------------------------------------
def test_draw_figures_adds_qann_outcomes_when_the_paper_qann_kept_details(
    captured, monkeypatch, tmp_path, study_settings, study_searches, study_trials
):
    for name in ("activations", "trajectories"):  # nothing of the study's
        monkeypatch.setattr(_figures, name, lambda path: path)
    fit = _details(np.ones((10, 2)), n_iter=10)
    standardised = {"standardised": {"QANN": {0: fit}, "CANN": {0: fit}}}
    args = (str(tmp_path), study_settings, study_searches, study_trials)
    without = _figures.draw_figures(*args, standardised, comparisons=[])
    assert "qann_outcomes" not in without
    assert "cost_paper" not in without and "cost_standardised" in without
    paper = {"paper": {"QANN": {0: fit, 1: fit, 2: fit}, "CANN": {0: fit}}}
    figures = _figures.draw_figures(*args, {**paper, **standardised}, comparisons=[])
    assert set(figures) - set(without) == {
        "qann_outcomes",
        "cost_paper",
        "predictions_paper",
        "residuals_paper",
    }
    assert "learning" in figures and "robustness" in figures
