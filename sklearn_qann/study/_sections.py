"""The report's sections, each a function of the study's results.

Every section is a function ``section(results) -> list of blocks``
(:mod:`._render`'s blocks), empty when the study did not run that part;
:data:`SECTIONS` is their order and :func:`report_blocks` the whole
report. Every number comes from the results passed in.
"""

from __future__ import annotations

import os

import pandas as pd

from . import _tables
from ._claims import claims_summary, paper_claims, paper_floor_check
from ._cusp import cusp_verdict
from ._findings import (
    fragility_table,
    learning_rows,
    learning_table,
    noise_findings,
    size_penalties,
)
from ._render import bullets, count, figure, heading, paragraph, table
from ._robustness import MISMATCH
from ._settings import ROBOT_RANGES
from ._statistics import LEARNED_R2
from ._summary import summary_points


def _figure(results, name, caption):
    """A figure block for figure ``name``, by its path beside the report."""
    path = os.path.join("figures", os.path.basename(results.figures[name]))
    return figure(path, caption)


def _repeats(s):
    """How often each swarm runs, in words."""
    if s.swarm_seeds == 1:
        return "each runs once"
    return f"each is repeated with {s.swarm_seeds} seeds"


def _swarm_words(s):
    if not s.swarm_patience:
        return f"each swarm runs all its steps, as the paper's did, and {_repeats(s)}"
    return (
        f"each swarm stops once its best hold-out RMSE has not improved by "
        f"{s.swarm_tol:g} standard deviations of the targets in "
        f"{s.swarm_patience} steps, where the paper's ran all its steps (the "
        f"compute section gives what a step costs), and {_repeats(s)}"
    )


def title_section(results):
    """The title and what was run."""
    s = results.settings
    return [
        heading(1, "QANN vs CANN: identifying robot mass and inertia"),
        paragraph(
            f"Preset {s.preset!r}, seed {s.seed}: {s.n_trials} paired trials "
            f"per protocol on randomised {s.n_train}/{s.n_val} splits of "
            f"{s.n_train + s.n_val} simulated robots (mass U[5, 20] kg, yaw "
            f"inertia U[0.1, 0.25] kg m^2). The paper's protocol trains by "
            f"gradient descent for all {s.epochs} epochs at a learning rate a "
            f"{s.n_particles}-particle swarm tunes; the standardised protocol "
            f"scales features and targets and trains by L-BFGS for at most "
            f"{s.epochs} iterations at an L2 penalty the swarm tunes "
            f"({_swarm_words(s)}). Reproduction of Numbi, Fazilat & Zioui, "
            "Mathematics 2025, 13, 2856."
        ),
    ]


def summary_section(results):
    """What was reproduced, what was not, what the study adds."""
    return [heading(2, "Summary"), bullets(summary_points(results))]


def verdict_section(results):
    """The verdict table, how to read it, and the verdicts' sentences."""
    return [
        heading(2, "Verdict"),
        paragraph(
            "A fit learned a target when its validation R^2 against the mean "
            f"predictor (the training robots' mean) is at least {LEARNED_R2:g}; "
            "a network that learns in some trials and fails in others has a "
            "two-way outcome, and its mean error describes neither. So each "
            "comparison asks two questions: how often each network learned "
            "(McNemar's exact test on the paired outcomes, rates with Wilson "
            "95 % intervals), and, over the trials in which both learned, "
            "which has the lower validation RMSE. The second test follows the "
            "design: randomised splits of one pool of robots share most of "
            "their training robots, so their paired differences are "
            "correlated and Nadeau & Bengio's corrected resampled t-test "
            "applies; the 50/21 trials each draw robots of their own and use "
            f"the paired t-test. The report's {results.n_tests} tests are "
            "corrected together by Holm's method (the adjusted p in "
            "brackets); significance at 5 %. 'neither learned': both networks "
            "learned in fewer than half the trials."
        ),
        table(_tables.verdict_table(results.comparisons)),
        bullets(results.verdicts),
    ]


def claims_section(results):
    """The paper's claims, each against this study's numbers."""
    s = results.settings
    claims = paper_claims(results.trials, results.comparisons, s)
    return [
        heading(2, "What this means for the paper's claims"),
        paragraph(
            "The paper's conclusion claims that over 100 trials QANN consistently "
            "outperformed CANN: training RMSE for mass 0.0031 -> 0.0028 kg, "
            "validation RMSE for inertia 0.125 -> 0.0195 kg m^2, faster "
            "convergence and better stability; that CANN overfits; and it "
            "states a second configuration of 50 training and 21 validation "
            "robots. Each claim, on the randomised "
            f"{s.n_train}/{s.n_val} splits (and the 50/21 trials), against "
            "this study's numbers:"
        ),
        bullets(claims_summary(claims)),
        table(claims),
        paragraph(
            "The paper's own numbers against predicting the mean: the mean "
            "predictor's RMSE on the paper's ranges is the spread of a uniform "
            "target (range / sqrt(12)). A published error above it is worse "
            "than predicting every robot's target as the range's middle."
        ),
        table(paper_floor_check()),
    ]


def table3_section(results):
    """Table 3's analogue: the tuned values, swarm seed by swarm seed."""
    s = results.settings
    return [
        heading(2, "Table 3 analogue: the tuned values"),
        paragraph(
            "Both networks are 20-20-2: QANN with Q-ReLU hidden units and a "
            "Q-Linear output, CANN with ReLU hidden units and a linear output. "
            "Each swarm tunes on robots of its own (not the trials'), scoring a "
            "value by the RMSE on one 80/20 hold-out split (the paper's "
            "fitness): in the targets' units under the paper protocol (mass "
            "dominates it), in standard deviations of the targets under the "
            "standardised one. L-BFGS has no learning rate: under the "
            "standardised protocol the swarm tunes the L2 penalty. "
            + (
                f"Each swarm runs {s.swarm_seeds} times, each time with its own "
                "swarm, hold-out split and network seed; the randomised trials "
                "run at every seed's value, and the verdict table gives each "
                "seed's verdicts. "
                if s.swarm_seeds > 1
                else "Each swarm runs once. "
            )
            + "The paper protocol's swarm trains its candidates in "
            f"{'single' if s.search_dtype == 'float32' else 'double'} "
            "precision, the trials in double. The paper's values are Table "
            "3's, as published; the trials at them are the 'Table 3 rates' "
            "rows."
        ),
        table(_tables.table3(results.searches)),
        _figure(
            results,
            "swarm",
            "Each swarm's best hold-out RMSE per step, and every particle",
        ),
    ]


def fragility_section(results):
    """How the verdict depends on the tuned value: seeds, Table 3, sizes."""
    s = results.settings
    fragility = fragility_table(results.trials, results.searches, s)
    if fragility.empty:
        return []
    return [
        heading(2, "What the verdict depends on: the tuned value"),
        paragraph(
            "The randomised splits' verdicts at each swarm seed's value (a "
            "rerun on another CPU rounds differently, which can move a "
            "swarm's pick on a flat fitness as a new seed does):"
        ),
        table(_tables.replication_table(results.comparisons, s)),
        paragraph(
            "The paper's fitness scores each value on one hold-out split with "
            "one network seed, so a swarm can pick a value that only that "
            "seed's initial weights handle. Each row trains the trials at one "
            "value: each swarm seed's, the paper's own Table 3 learning rate, "
            "and, for the standardised protocol's small training sets, the "
            "penalty tuned at that size. It gives how often the networks "
            "learned and their errors where they did."
        ),
        table(fragility),
    ] + (
        [
            paragraph(
                "The standardised protocol's L2 penalty tuned on the first n "
                "tuning robots (the learning curve's small sizes and the 50/21 "
                "trials' 50):"
            ),
            table(size_penalties(results.searches)),
        ]
        if any(key.size for key in results.searches)
        else []
    )


def table4_section(results):
    """Table 4's analogue per protocol, with the trial-0 figures."""
    s = results.settings
    blocks = []
    for protocol in s.protocols:
        step = "epoch" if protocol == "paper" else "iteration"
        blocks += [
            heading(2, f"Table 4 analogue: {protocol} protocol"),
            paragraph(
                f"Training RMSE at the {step}s of Table 4 (scaled to {s.epochs}), "
                f"mean over the fits of the {s.n_trials} trials, learned and "
                "failed fits apart, and validation RMSE, beside the paper's "
                "published numbers (5000 epochs of gradient descent on "
                "1000/100 robots and unnormalised data). The mean predictor's "
                "validation RMSE is the floor: a model at or above it learned "
                "nothing."
                + (
                    " Every fit ran all its epochs unless it diverged."
                    if protocol == "paper"
                    else " An L-BFGS fit stops when it has converged; its "
                    "columns carry the last value forward."
                )
            ),
            table(_tables.table4(results.trials, protocol, s.epochs)),
            _figure(
                results,
                f"cost_{protocol}",
                f"Training RMSE per {step}, trial 0, {protocol} protocol (paper "
                "Fig. 7); a fit that diverged or collapsed is marked where it "
                "ended",
            ),
            _figure(
                results,
                f"predictions_{protocol}",
                f"Predicted against actual, trial 0, {protocol} protocol (Figs. 8-10)",
            ),
            _figure(
                results,
                f"residuals_{protocol}",
                f"Residuals (predicted - actual) against actual, trial 0, {protocol} "
                "protocol",
            ),
        ]
        if protocol == "standardised" and results.cusp is not None:
            blocks += cusp_blocks(results)
        if protocol == "paper" and "qann_outcomes" in results.figures:
            blocks.append(
                _figure(
                    results,
                    "qann_outcomes",
                    "A QANN trial that learned mass and one that failed, paper "
                    "protocol (validation robots; CANN of the same trial in grey)",
                )
            )
    return blocks


def cusp_blocks(results):
    """QANN's residual spike at the mid-range, tested against its output's kink."""
    blocks = [
        heading(3, "QANN's residual spike at mid-range targets"),
        paragraph(
            "QANN's output activation, Q-Linear, is z P0(z) below zero and "
            "z P1(z) above: continuous with a continuous slope, but its "
            "curvature jumps from -pi/4 to +pi/4 at z = 0, and under the "
            "standardised protocol z = 0 is the training robots' mean target. "
            "Does QANN's error peak there, and is the kink the cause? The test moves "
            "the kink: trial 0's QANN is fitted again with the standardised "
            "targets shifted by one sd (the kink then sits one sd lower) and "
            "with a linear output (no kink); the residuals' RMS is compared "
            "over 20 bins of each target's range."
        ),
        bullets(cusp_verdict(results.cusp["rows"], ROBOT_RANGES)),
    ]
    if "cusp" in results.figures:
        blocks.append(
            _figure(
                results,
                "cusp",
                "QANN's training residuals, trial 0, standardised protocol: as "
                "fitted, with the kink moved, and with a linear output",
            )
        )
    return blocks


def comparison_section(results):
    """Every comparison in full, the trials' spread and their convergence."""
    return [
        heading(2, "QANN against CANN where both learned"),
        paragraph(
            "Means ± sd over the trials in which both networks learned the "
            "target, the test of the design (its Wilcoxon signed-rank p beside "
            "it), and its power: the difference this many trials detect at 80 "
            "% power, and, under the randomised splits, the difference no "
            "number of trials gets below, since the trials share training "
            "robots."
        ),
        table(_tables.comparison_table(results.comparisons)),
        _figure(results, "trials", "Validation RMSE over the trials"),
        heading(3, "Convergence: epochs (iterations) to a training R^2 of 0.99"),
        table(_tables.convergence_table(results.trials)),
    ]


def learning_section(results):
    """The learning curve: where the two networks cross."""
    s = results.settings
    if learning_rows(results.trials, s).empty:
        return []
    return [
        heading(2, "Where the two networks cross: the learning curve"),
        paragraph(
            f"Validation RMSE against the number of training robots: trial j "
            f"(j < {s.learning_trials}) trains both networks on the first robots "
            "of its own training set and validates them on its validation set; "
            "the largest size is the randomised split itself. The standardised "
            "protocol's penalty is tuned at each size up to a quarter of the "
            "tuning robots (a swarm on that many robots, its fitness the mean "
            "over 5 hold-out splits), above that the one tuned on all of them; "
            "the paper protocol keeps its tuned learning rate. At small sizes "
            "two trials share few training robots (about size / "
            f"{s.n_train + s.n_val} of them), so below a tenth of the pool the "
            "difference is tested by the paired t-test, from there on by the "
            "corrected resampled t-test; the figure's intervals are the "
            "table's. The crossover is where the mean difference changes sign "
            "(interpolated in log size), with a bootstrap over the trials for "
            "its uncertainty."
        ),
        bullets(results.learning),
        table(learning_table(results.learning_comparisons)),
        _figure(results, "learning", "Validation RMSE against training robots"),
    ]


def noise_section(results):
    """The sensor-noise sweep: networks and least squares on the same robots."""
    return [
        heading(2, "Sensor noise: networks and least squares on the same robots"),
        paragraph(
            "Position noise of the given sd on every sample. Networks: trained and "
            "validated on noisy features. Least squares on the equations of "
            "motion, on the validation robots' logs with the very same noise; "
            "its Savitzky-Golay smoothing is chosen from each log itself (its "
            "noise estimated from the log), not from the known noise. Twice: "
            "'least squares (true forces: oracle)' is given the simulation's "
            "generalised forces, tyre forces included, computed from the true "
            "state; no robot measures them, so it is an oracle no robot can "
            "run. 'least squares (logged commands)' rebuilds the forces from "
            "the logged drive force and steering angle through the tyre model "
            "at the measured velocities, as a robot's log allows; with the "
            "tyres known exactly here, its extra error is the measurement "
            "noise in those velocities."
        ),
        table(_tables.noise_table(results.trials)),
        bullets(noise_findings(results.trials)),
        _figure(results, "noise", "Validation RMSE against sensor noise"),
    ]


#: The mismatched constants in words.
CONSTANT_WORDS = {
    "cornering_front": "front cornering stiffness",
    "cornering_rear": "rear cornering stiffness",
    "viscous_surge": "surge damping",
    "viscous_sway": "sway damping",
    "viscous_yaw": "yaw damping",
}


def _factor_ranges():
    """:data:`MISMATCH` in words, grouped by range."""
    groups = {}
    for name, span in MISMATCH.items():
        groups.setdefault(span, []).append(
            CONSTANT_WORDS.get(name, name.replace("_", " "))
        )
    return "; ".join(
        f"{', '.join(names)} each x U[{low:g}, {high:g}]"
        for (low, high), names in groups.items()
    )


def _robustness_text(s):
    n_train, n_test = s.robustness_robots
    penalty = (
        "the L2 penalty the swarm tuned for that protocol"
        if "standardised" in s.protocols
        else "its default L2 penalty"
    )
    return (
        "Every robot above has the nominal constants except mass and inertia; "
        "a real robot's tyres and damping are not known that well. Here the "
        "test robots are mismatched: each constant drawn apart, as a factor "
        f"of its nominal value ({_factor_ranges()}). Each network, under the "
        "standardised protocol (features and targets scaled to zero mean and "
        f"unit variance, L-BFGS, {penalty}), is trained on {n_train} robots with the nominal "
        "constants, or on the same robots with constants drawn like the test "
        f"robots' (randomised training), and tested on {n_test} mismatched "
        "robots; the nominal-trained network on the same test robots with "
        "nominal constants is the reference. Paper features: the 20-window "
        "position RMSE; rich: along-track, cross-track and heading error, the "
        "mean and the RMS of each per window. All features are noise-free: the "
        "point is the mismatch, not the noise. "
        f"{count(s.robustness_trials, 'trial')}, each with "
        "robots and a seed of its own, shared by its conditions; mean ± sd "
        "over the trials, bias = mean of predicted - true."
    )


def robustness_section(results):
    """The robustness section: its text, table, sentences and figure."""
    if _tables.robustness_rows(results.trials).empty:
        return []
    return [
        heading(2, "Robustness: constants the identifier does not know"),
        paragraph(_robustness_text(results.settings)),
        table(_tables.robustness_table(results.trials)),
        bullets(results.robustness),
        _figure(
            results,
            "robustness",
            "Validation RMSE per condition: nominal against randomised training",
        ),
    ]


def health_section(results):
    """Diverged, collapsed and failed fits."""
    return [
        heading(2, "Fit health"),
        paragraph(
            "Diverged: the loss stopped being finite or grew a million-fold (the "
            "only reason a gradient-descent fit stops before its last epoch); "
            "ran short: a gradient-descent fit that ended early without "
            "diverging (none should); collapsed: an output's predictions were "
            "constant. Such fits stay in the statistics with their honest "
            "errors."
        ),
        table(_tables.health_table(results.trials, results.settings.epochs)),
    ]


def robots_section(results):
    """The paths the robots follow and the activations."""
    return [
        heading(2, "The robots and the activations"),
        _figure(results, "trajectories", "Desired and actual paths (paper Fig. 6)"),
        _figure(
            results, "activations", "Activations and derivatives (paper Figs. 3-5)"
        ),
    ]


def _wall_time(invocations):
    """The wall time of every invocation, in words."""
    total = sum(inv["wall_seconds"] for inv in invocations)
    parts = [
        f"{inv['wall_seconds']:.0f} s for invocation {i + 1}"
        + (
            f" (with the {inv['search_splits']}-split fitness)"
            if inv.get("search_splits")
            else ""
        )
        for i, inv in enumerate(invocations)
    ]
    return (
        f"wall time: {total:.0f} s ({total / 60:.1f} min) in "
        f"{count(len(invocations), 'invocation')}"
        + (f" ({'; '.join(parts)})" if len(parts) > 1 else "")
        + (
            f", on {invocations[0]['cpu_count']} cores"
            + (
                " (every core)"
                if invocations[0]["n_jobs"] in (-1, None)
                else f" ({invocations[0]['n_jobs']} parallel fits)"
            )
            if invocations
            else ""
        )
    )


def _fit_time(searches, records):
    """The searches' and the trial fits' CPU time, in words."""
    own = [r for r in records if r["key"].startswith("robustness_")]
    return (
        f"fit time of the searches: "
        f"{sum(s['seconds'] for s in searches.values()):.0f} s; "
        f"of the {len(records)} trial fits: "
        f"{sum(r['seconds'] for r in records):.0f} s "
        "(CPU-seconds over the workers), of which the robustness section's "
        f"{len(own)} tasks, simulations included: "
        f"{sum(r['seconds'] for r in own):.0f} s"
    )


def _short_commit(commit):
    """The commit's first 12 digits, ``+dirty`` kept."""
    if not commit:
        return "-"
    return commit[:12] + ("+dirty" if commit.endswith("+dirty") else "")


def _reproducibility(invocations):
    """What a rerun reproduces, as it is."""
    dirty = [
        i + 1
        for i, inv in enumerate(invocations)
        if "dirty" in (inv.get("commit") or "")
    ]
    words = (
        "A rerun of the same command at the same commit on the same machine "
        "reproduces every number (every seed derives from the study's seed, "
        "and the fits' floating-point order is fixed); on another CPU the "
        "fits' rounding differs, which can move a swarm's pick on a flat "
        "fitness and with it the trials' numbers: the verdicts per swarm "
        "seed ('What the verdict depends on') show what moves with the pick."
    )
    if dirty:
        words += (
            f" Invocation {', '.join(map(str, dirty))} ran from a tree with "
            "uncommitted changes: its commit does not reproduce it."
        )
    return words


def compute_section(results):
    """Files, then the wall time of every invocation and its phases."""
    invocations = results.invocations
    rows = [
        {
            "invocation": i + 1,
            "started (UTC)": inv["started"],
            "commit": _short_commit(inv.get("commit")),
            "phase": phase,
            "wall [s]": round(seconds, 1),
        }
        for i, inv in enumerate(invocations)
        for phase, seconds in inv["phases"].items()
    ]
    return [
        heading(2, "Files and compute"),
        paragraph(_reproducibility(invocations)),
        bullets(
            [
                "trials.csv: one row per trial, network and protocol, every metric",
                "config.json: the settings, package versions and commit, machine",
                "compute.json: each invocation's wall time and phases",
                "cv_results/: every candidate each swarm evaluated",
                "figures/: the PNG figures",
                _wall_time(invocations),
                _fit_time(results.searches, results.records),
            ]
        ),
        table(pd.DataFrame(rows)) if rows else paragraph("No work was timed."),
    ]


#: The report's sections, in order.
SECTIONS = (
    title_section,
    summary_section,
    verdict_section,
    claims_section,
    table3_section,
    fragility_section,
    table4_section,
    comparison_section,
    learning_section,
    noise_section,
    robustness_section,
    health_section,
    robots_section,
    compute_section,
)


def report_blocks(results):
    """Every block of the report, section by section (:data:`SECTIONS`)."""
    return [block for section in SECTIONS for block in section(results)]
