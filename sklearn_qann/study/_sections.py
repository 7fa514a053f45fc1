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
from ._claims import claims_summary, paper_claims
from ._findings import fragility_table, learning_rows, learning_table
from ._render import bullets, count, figure, heading, paragraph, table
from ._robustness import MISMATCH


def _figure(results, name, caption):
    """A figure block for figure ``name``, by its path beside the report."""
    path = os.path.join("figures", os.path.basename(results.figures[name]))
    return figure(path, caption)


def _swarm_words(s):
    if not s.swarm_patience:
        return "every swarm runs all its steps"
    return (
        f"the standardised protocol's swarm stops once its best hold-out RMSE has "
        f"not improved by {s.swarm_tol:g} standard deviations of the targets in "
        f"{s.swarm_patience} steps; the paper protocol's runs all its steps, as "
        "published"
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
            f"inertia U[0.1, 0.25] kg m^2), {s.epochs} epochs, learning rates "
            f"tuned by a {s.n_particles} x {s.n_iterations} particle swarm "
            f"({_swarm_words(s)}). Reproduction of Numbi, Fazilat & Zioui, "
            "Mathematics 2025, 13, 2856."
        ),
    ]


def verdict_section(results):
    """The verdict table, how to read it, and the verdicts' sentences."""
    return [
        heading(2, "Verdict"),
        table(_tables.verdict_table(results.comparisons)),
        paragraph(
            "QANN - CANN paired differences of validation RMSE (lower is better), "
            "with their 95 % interval and p-value; 'collapsed' counts the trials "
            "in which a network's output for that target was constant, the mean "
            "predictor or no better. Over randomised splits the verdict rests on "
            "Nadeau & Bengio's corrected resampled t-test (training sets overlap "
            "between trials); on the fixed 50/21 split on the Wilcoxon signed-rank "
            "test. Significance at 5 %; where there is no significant difference "
            "the sentence gives the smallest difference the t-test could have "
            "detected at 80 % power with this many trials."
        ),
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
            "convergence and better stability. Each claim, on the randomised "
            f"{s.n_train}/{s.n_val} splits, against this study's numbers:"
        ),
        bullets(claims_summary(claims)),
        table(claims),
    ]


def table3_section(results):
    """Table 3's analogue: the architectures and the tuned values."""
    return [
        heading(2, "Table 3 analogue: architecture and tuned learning rates"),
        paragraph(
            "The swarm tunes on its own robots (not the trials'), scoring one 80/20 "
            "hold-out split by RMSE (the paper's fitness): in the targets' units "
            "under the paper protocol, in standardised units under the standardised "
            "one. L-BFGS has no learning rate: under the standardised protocol the "
            "swarm tunes its L2 penalty alpha. The paper protocol's swarm trains "
            f"its candidates in {results.settings.search_dtype} (the trials in "
            "float64). The paper's values are Table 3's, as published."
        ),
        table(_tables.table3(results.searches)),
        _figure(
            results,
            "swarm",
            "The swarm's best hold-out RMSE per step, and every particle",
        ),
    ]


def fragility_section(results):
    """How fragile the paper protocol's tuned learning rate is."""
    s = results.settings
    fragility = fragility_table(results.trials, results.searches, s)
    if fragility.empty:
        return []
    text = (
        "The paper's fitness scores each learning rate on one hold-out split "
        "with one seed, so the swarm can pick a value that only that seed's "
        "initial weights handle. The trials then train at that value with "
        "their own seeds and splits: the share of them that collapse shows "
        "how fragile the choice is."
    )
    if any(key.splits > 1 for key in results.searches):
        text += (
            f" The second fitness is the mean hold-out RMSE over {s.search_splits} "
            "random 80/20 splits of the tuning robots (the first is the paper's "
            "split); its swarm stops like the standardised protocol's, and its "
            "trials repeat the randomised splits at its value."
        )
    else:
        text += (
            " `--search-splits K` adds a search whose fitness is the mean over K "
            "hold-out splits, and the trials at its value."
        )
    return [
        heading(2, "How fragile the tuned learning rate is (paper protocol)"),
        paragraph(text),
        table(fragility),
    ]


def table4_section(results):
    """Table 4's analogue per protocol, with the trial-0 figures."""
    s = results.settings
    blocks = []
    for protocol in s.protocols:
        blocks += [
            heading(2, f"Table 4 analogue: {protocol} protocol"),
            paragraph(
                f"Training RMSE at the epochs of Table 4 (scaled to {s.epochs} "
                f"epochs), mean over the {s.n_trials} trials, and validation RMSE, "
                "beside the paper's published numbers (they are for 5000 epochs on "
                "1000/100 robots and unnormalised data). The mean predictor's "
                "validation RMSE is the floor: a model at or above it learned nothing."
            ),
            table(_tables.table4(results.trials, protocol, s.epochs)),
            _figure(
                results,
                f"cost_{protocol}",
                f"Cost per epoch, trial 0, {protocol} protocol (paper Fig. 7); a fit "
                "that diverged, collapsed or stopped early is marked where it ended",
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
    return blocks


def comparison_section(results):
    """Every comparison in full, the trials' spread and their convergence."""
    return [
        heading(2, "QANN against CANN over the trials"),
        table(_tables.comparison_table(results.comparisons)),
        _figure(results, "trials", "Validation RMSE over the trials"),
        heading(3, "Convergence: epochs to a training R^2 of 0.99"),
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
            "of its own training set and validates them on its validation set, at "
            "the value each swarm tuned; the largest size is the randomised split "
            "itself. The difference's interval uses the corrected resampled "
            "t-test at each size; the crossover is where the mean difference "
            "changes sign (interpolated in log size), with a bootstrap over "
            "the trials for its uncertainty."
        ),
        bullets(results.learning),
        table(learning_table(results.trials, s)),
        _figure(results, "learning", "Validation RMSE against training robots"),
    ]


def noise_section(results):
    """The sensor-noise sweep: networks and least squares on the same robots."""
    return [
        heading(2, "Sensor noise: networks and least squares on the same robots"),
        paragraph(
            "Position noise of the given sd on every sample. Networks: trained and "
            "validated on noisy features. Least squares (identify_least_squares, "
            "Savitzky-Golay window tuned to the noise) on the validation robots' "
            "logs with the very same noise, twice: 'least squares (true forces: "
            "oracle)' is given the simulation's generalised forces, tyre forces "
            "included, computed from the true state; no robot measures them, so "
            "it is an oracle no robot can run. 'least squares (logged commands)' "
            "rebuilds the forces from the logged drive force and steering angle "
            "through the tyre model at the measured velocities, as a robot's log "
            "allows; with the tyres known exactly here, its extra error is the "
            "measurement noise in those velocities."
        ),
        table(_tables.noise_table(results.trials)),
        _figure(results, "noise", "Validation RMSE against sensor noise"),
    ]


def _factor_ranges():
    """:data:`MISMATCH` in words, grouped by range."""
    groups = {}
    for name, span in MISMATCH.items():
        groups.setdefault(span, []).append(name)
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
        "standardised protocol (StandardScaler on features and targets, "
        f"L-BFGS, {penalty}), is trained on {n_train} robots with the nominal "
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
            "Diverged: the loss stopped being finite or grew a million-fold; "
            "collapsed: an output's predictions were constant or no better than the "
            "mean. Such fits stay in the statistics with their honest errors."
        ),
        table(_tables.health_table(results.trials)),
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
            f" (--search-splits {inv['search_splits']})"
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
            f", on {invocations[0]['cpu_count']} cores (n_jobs "
            f"{invocations[0]['n_jobs']})"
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


def compute_section(results):
    """Files, then the wall time of every invocation and its phases."""
    invocations = results.invocations
    rows = [
        {
            "invocation": i + 1,
            "started (UTC)": inv["started"],
            "commit": (inv.get("commit") or "-")[:12],
            "phase": phase,
            "wall [s]": round(seconds, 1),
        }
        for i, inv in enumerate(invocations)
        for phase, seconds in inv["phases"].items()
    ]
    return [
        heading(2, "Files and compute"),
        bullets(
            [
                "trials.csv: one row per trial, network and protocol, every metric",
                "config.json: the settings, package versions and commit, machine",
                "compute.json: each invocation's wall time and phases",
                "cv_results/: each search's cv_results_",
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
