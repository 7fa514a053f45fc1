"""The study's figures: what each one marks, drawn from made-up results."""

import numpy as np
import pandas as pd
import pytest

from sklearn_qann.study import _figures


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


def test_learning_curve_draws_each_network_and_protocol(captured):
    rows = pd.DataFrame(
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
    _figures.learning_curve(rows, "unused.png")
    (fig,) = captured
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert set(labels) == {
        "CANN, paper",
        "CANN, standardised",
        "QANN, paper",
        "QANN, standardised",
        "mean predictor",
    }
    assert fig.axes[0].get_xscale() == "log"
