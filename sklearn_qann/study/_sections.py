"""The report's sections, as blocks for :mod:`._report`'s renderers.

:func:`report_blocks` lays out the whole report from the study's results:
the verdict table first, then the paper's claims, its tables and figures,
ours, and the compute. Every number comes from the results passed in.
"""

from __future__ import annotations

import os

import pandas as pd

from . import _findings, _report
from ._robustness import MISMATCH


def _swarm_words(s):
    stop = (
        f"the standardised protocol's swarm stops once its best hold-out RMSE has "
        f"not improved by {s['swarm_tol']:g} standard deviations of the targets in "
        f"{s['swarm_patience']} steps; the paper protocol's runs all its steps, as "
        "published"
        if s["swarm_patience"]
        else "every swarm runs all its steps"
    )
    return stop


def report_blocks(
    settings, searches, split_searches, trials, comps, figures, records, invocations
):
    """Every block of the report, in order."""
    s = settings
    rel = {k: os.path.join("figures", os.path.basename(v)) for k, v in figures.items()}
    claims = _findings.paper_claims(trials, comps, s)
    blocks = [
        ("h", 1, "QANN vs CANN: identifying robot mass and inertia"),
        (
            "p",
            (
                f"Preset {s['preset']!r}, seed {s['seed']}: {s['n_trials']} paired trials "
                f"per protocol on randomised {s['n_train']}/{s['n_val']} splits of "
                f"{s['n_train'] + s['n_val']} simulated robots (mass U[5, 20] kg, yaw "
                f"inertia U[0.1, 0.25] kg m^2), {s['epochs']} epochs, learning rates "
                f"tuned by a {s['n_particles']} x {s['n_iterations']} particle swarm "
                f"({_swarm_words(s)}). Reproduction of Numbi, Fazilat & Zioui, "
                "Mathematics 2025, 13, 2856."
            ),
        ),
        ("h", 2, "Verdict"),
        ("table", _report.verdict_table(comps)),
        (
            "p",
            (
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
        ),
        ("list", [c["verdict"] for c in comps]),
        ("h", 2, "What this means for the paper's claims"),
        (
            "p",
            (
                "The paper's conclusion claims that over 100 trials QANN consistently "
                "outperformed CANN: training RMSE for mass 0.0031 -> 0.0028 kg, "
                "validation RMSE for inertia 0.125 -> 0.0195 kg m^2, faster "
                "convergence and better stability. Each claim, on the randomised "
                f"{s['n_train']}/{s['n_val']} splits, against this study's numbers:"
            ),
        ),
        ("list", _findings.claims_summary(claims)),
        ("table", claims),
        ("h", 2, "Table 3 analogue: architecture and tuned learning rates"),
        (
            "p",
            (
                "The swarm tunes on its own robots (not the trials'), scoring one 80/20 "
                "hold-out split by RMSE (the paper's fitness): in the targets' units "
                "under the paper protocol, in standardised units under the standardised "
                "one. L-BFGS has no learning rate: under the standardised protocol the "
                "swarm tunes its L2 penalty alpha. The paper protocol's swarm trains "
                f"its candidates in {s['search_dtype']} (the trials in float64). The "
                "paper's values are Table 3's, as published."
            ),
        ),
        ("table", _report.table3(searches)),
        (
            "fig",
            rel["swarm"],
            "The swarm's best hold-out RMSE per step, and every particle",
        ),
        *_fragility_blocks(settings, searches, split_searches, trials),
    ]
    for protocol in s["protocols"]:
        blocks += [
            ("h", 2, f"Table 4 analogue: {protocol} protocol"),
            (
                "p",
                (
                    f"Training RMSE at the epochs of Table 4 (scaled to {s['epochs']} "
                    f"epochs), mean over the {s['n_trials']} trials, and validation RMSE, "
                    "beside the paper's published numbers (they are for 5000 epochs on "
                    "1000/100 robots and unnormalised data). The mean predictor's "
                    "validation RMSE is the floor: a model at or above it learned nothing."
                ),
            ),
            ("table", _report.table4(trials, protocol, s["epochs"])),
            (
                "fig",
                rel[f"cost_{protocol}"],
                f"Cost per epoch, trial 0, {protocol} protocol (paper Fig. 7); a fit "
                "that diverged, collapsed or stopped early is marked where it ended",
            ),
            (
                "fig",
                rel[f"predictions_{protocol}"],
                f"Predicted against actual, trial 0, {protocol} protocol (Figs. 8-10)",
            ),
            (
                "fig",
                rel[f"residuals_{protocol}"],
                f"Residuals (predicted - actual) against actual, trial 0, {protocol} "
                "protocol",
            ),
        ]
    blocks += [
        ("h", 2, "QANN against CANN over the trials"),
        ("table", _report.comparison_table(comps)),
        ("fig", rel["trials"], "Validation RMSE over the trials"),
        ("h", 3, "Convergence: epochs to a training R^2 of 0.99"),
        ("table", _report.convergence_table(trials)),
        *_learning_blocks(settings, trials, rel),
        ("h", 2, "Sensor noise: networks and least squares on the same robots"),
        (
            "p",
            (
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
        ),
        ("table", _report.noise_table(trials)),
        ("fig", rel["noise"], "Validation RMSE against sensor noise"),
        *_robustness_blocks(settings, trials, rel),
        ("h", 2, "Fit health"),
        (
            "p",
            (
                "Diverged: the loss stopped being finite or grew a million-fold; "
                "collapsed: an output's predictions were constant or no better than the "
                "mean. Such fits stay in the statistics with their honest errors."
            ),
        ),
        ("table", _report.health_table(trials)),
        ("h", 2, "The robots and the activations"),
        ("fig", rel["trajectories"], "Desired and actual paths (paper Fig. 6)"),
        ("fig", rel["activations"], "Activations and derivatives (paper Figs. 3-5)"),
        *_compute_blocks(searches, split_searches, records, invocations),
    ]
    return blocks


def _compute_blocks(searches, split_searches, records, invocations):
    """Files, then the wall time of every invocation and its phases."""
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
    wall = (
        f"wall time: {total:.0f} s ({total / 60:.1f} min) in "
        f"{_count(len(invocations), 'invocation')}"
        + (f" ({'; '.join(parts)})" if len(parts) > 1 else "")
        + (
            f", on {invocations[0]['cpu_count']} cores (n_jobs "
            f"{invocations[0]['n_jobs']})"
            if invocations
            else ""
        )
    )
    every = [*searches.values(), *split_searches.values()]
    return [
        ("h", 2, "Files and compute"),
        (
            "list",
            [
                "trials.csv: one row per trial, network and protocol, every metric",
                "config.json: the settings, package versions and commit, machine",
                "compute.json: each invocation's wall time and phases",
                "cv_results/: each search's cv_results_",
                "figures/: the PNG figures",
                wall,
                f"fit time of the searches: {sum(x['seconds'] for x in every):.0f} s; "
                f"of the {len(records)} trial fits: {sum(r['seconds'] for r in records):.0f} s "
                f"(CPU-seconds over the workers), {_robustness_seconds(records)}",
            ],
        ),
        ("table", pd.DataFrame(rows)) if rows else ("p", "No work was timed."),
    ]


def _fragility_blocks(settings, searches, split_searches, trials):
    table = _findings.fragility_table(trials, searches, split_searches, settings)
    if table.empty:
        return []
    text = (
        "The paper's fitness scores each learning rate on one hold-out split "
        "with one seed, so the swarm can pick a value that only that seed's "
        "initial weights handle. The trials then train at that value with "
        "their own seeds and splits: the share of them that collapse shows "
        "how fragile the choice is."
    )
    if split_searches:
        k = settings["search_splits"]
        text += (
            f" The second fitness is the mean hold-out RMSE over {k} random 80/20 "
            "splits of the tuning robots (the first is the paper's split); its "
            "swarm stops like the standardised protocol's, and its trials repeat "
            "the randomised splits at its value."
        )
    else:
        text += (
            " `--search-splits K` adds a search whose fitness is the mean over K "
            "hold-out splits, and the trials at its value."
        )
    return [
        ("h", 2, "How fragile the tuned learning rate is (paper protocol)"),
        ("p", text),
        ("table", table),
    ]


def _learning_blocks(settings, trials, rel):
    if "learning" not in rel:
        return []
    n = settings["learning_trials"]
    return [
        ("h", 2, "Where the two networks cross: the learning curve"),
        (
            "p",
            (
                f"Validation RMSE against the number of training robots: trial j "
                f"(j < {n}) trains both networks on the first robots of its own "
                "training set and validates them on its validation set, at the "
                "value each swarm tuned; the largest size is the randomised split "
                "itself. The difference's interval uses the corrected resampled "
                "t-test at each size; the crossover is where the mean difference "
                "changes sign (interpolated in log size), with a bootstrap over "
                "the trials for its uncertainty."
            ),
        ),
        ("list", _findings.learning_findings(trials, settings)),
        ("table", _findings.learning_table(trials, settings)),
        ("fig", rel["learning"], "Validation RMSE against training robots"),
    ]


def _robustness_seconds(records):
    """The robustness section's share of the trial fits' time, in words."""
    own = [r for r in records if r["key"].startswith("robustness_")]
    return (
        f"of which the robustness section's {len(own)} tasks, simulations "
        f"included: {sum(r['seconds'] for r in own):.0f} s"
    )


def _count(n, noun):
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _factor_ranges():
    """:data:`MISMATCH` in words, grouped by range."""
    groups = {}
    for name, span in MISMATCH.items():
        groups.setdefault(span, []).append(name)
    return "; ".join(
        f"{', '.join(names)} each x U[{low:g}, {high:g}]"
        for (low, high), names in groups.items()
    )


def _robustness_blocks(settings, trials, rel):
    """The robustness section: its text, table, sentences and figure."""
    if _report.robustness_rows(trials).empty:
        return []
    n_train, n_test = settings["robustness_robots"]
    tuned = "standardised" in settings["protocols"]
    return [
        ("h", 2, "Robustness: constants the identifier does not know"),
        (
            "p",
            (
                "Every robot above has the nominal constants except mass and inertia; "
                "a real robot's tyres and damping are not known that well. Here the "
                "test robots are mismatched: each constant drawn apart, as a factor "
                f"of its nominal value ({_factor_ranges()}). Each network, under the "
                "standardised protocol (StandardScaler on features and targets, "
                "L-BFGS, "
                + (
                    "the L2 penalty the swarm tuned for that protocol"
                    if tuned
                    else "its default L2 penalty"
                )
                + f"), is trained on {n_train} robots with the nominal constants, or "
                "on the same robots with constants drawn like the test robots' "
                f"(randomised training), and tested on {n_test} mismatched robots; "
                "the nominal-trained network on the same test robots with nominal "
                "constants is the reference. Paper features: the 20-window position "
                "RMSE; rich: along-track, cross-track and heading error, the mean "
                "and the RMS of each per window. All features are noise-free: the "
                "point is the mismatch, not the noise. "
                f"{_count(settings['robustness_trials'], 'trial')}, each with "
                "robots and a seed of its own, shared by its conditions; mean ± sd "
                "over the trials, bias = mean of predicted - true."
            ),
        ),
        ("table", _report.robustness_table(trials)),
        ("list", _report.robustness_findings(trials)),
        (
            "fig",
            rel["robustness"],
            "Validation RMSE per condition: nominal against randomised training",
        ),
    ]
