"""``run_study``: the paper's study end to end, resumable, with its report."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import shutil
import time

import joblib
import pandas as pd
from sklearn.utils import Bunch

from ._compute import ComputeLog, environment
from ._config import StudyError, differing_settings, make_settings
from ._cusp import run_cusp
from ._execute import Workspace, run_tasks
from ._figures import draw_figures
from ._report import write_report
from ._results import StudyResults, trial_details, trials_frame
from ._robustness import plan_robustness
from ._search import run_searches, tuned_params
from ._settings import SETTING_NAMES
from ._store import RecordStore, write_atomic
from ._tasks import derived_seeds
from ._trials import plan_data, plan_trials

#: What the study writes into its folder (and ``fresh=True`` removes).
OUTPUTS = (
    "_work",
    "figures",
    "cv_results",
    "config.json",
    "compute.json",
    "trials.csv",
    "report.md",
    "report.html",
)


def _check_out(out):
    out = os.path.abspath(os.fspath(out))
    if os.path.exists(out) and not os.path.isdir(out):
        raise StudyError(f"out: {out!r} is a file, not a folder.", "out")
    parent = os.path.dirname(out)
    while parent and not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if parent and not os.path.isdir(parent):
        raise StudyError(f"out: {parent!r} is a file, not a folder.", "out")
    return out


def _claim_folder(out, settings, fresh):
    """Refuse another study's folder unless ``fresh``; write config.json."""
    config = os.path.join(out, "config.json")
    if os.path.exists(config):
        with open(config) as f:
            old = json.load(f).get("settings")
        changed = differing_settings(old, settings)
        if changed and not fresh:
            raise StudyError(
                f"out: {out!r} holds another study (different {', '.join(changed)}); "
                "pass --fresh (fresh=True) to replace it, or choose another --out.",
                "out",
            )
    if fresh:
        for name in OUTPUTS:
            path = os.path.join(out, name)
            if os.path.isdir(path):
                shutil.rmtree(path)
            elif os.path.exists(path):
                os.unlink(path)
    os.makedirs(os.path.join(out, "_work"), exist_ok=True)
    text = json.dumps(
        {
            "settings": settings.to_dict(),
            "seeds": derived_seeds(settings),
            "environment": environment(),
        },
        indent=2,
    )
    write_atomic(config, text + "\n")


def _connect(scheduler):
    """A dask.distributed client of ``scheduler``, or None without one."""
    if scheduler is None:
        return None
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover - depends on the install
        raise StudyError(
            "scheduler: dask.distributed is not installed "
            "(pip install 'sklearn-qann[dask]').",
            "scheduler",
        ) from None
    return Client(scheduler)


def _compute(settings, workspace):
    """Simulate, search and run every trial; the searches, tasks, records."""
    t0 = time.perf_counter()
    data = plan_data(settings, n_jobs=workspace.n_jobs)
    workspace.log.phase("simulate the robots", time.perf_counter() - t0, work=False)
    searches = run_searches(settings, data.tuning, workspace)
    tuned = tuned_params(searches)
    tasks = plan_trials(settings, data, tuned) + plan_robustness(settings, tuned)
    n_new = sum(not workspace.store.has(t.key) for t in tasks)
    records = run_tasks(tasks, workspace, f"trials ({n_new} tasks)")
    new = not workspace.store.has("cusp_standardised_QANN_trial000")
    t0 = time.perf_counter()
    cusp = run_cusp(settings, data, tuned, workspace.store)
    if new and cusp is not None:
        workspace.log.phase("the output kink's test", time.perf_counter() - t0)
    return searches, tasks, records, cusp


def run_study(
    preset="quick",
    *,
    out="sklearn-qann-study",
    n_trials=None,
    n_train=None,
    n_val=None,
    epochs=None,
    n_particles=None,
    n_iterations=None,
    noise_mm=None,
    noise_trials=None,
    robustness_robots=None,
    robustness_trials=None,
    learning_sizes=None,
    learning_trials=None,
    swarm_patience=None,
    swarm_tol=None,
    search_splits=None,
    search_seeds=None,
    search_dtype=None,
    swarm_seeds=None,
    protocols=None,
    seed=None,
    n_jobs=None,
    scheduler=None,
    fresh=False,
    progress=True,
    echo=print,
):
    """Run the paper's study, beyond it, and write its report into ``out``.

    Each network's learning rate (L2 penalty for L-BFGS) is tuned by
    :class:`~sklearn_qann.PSOSearchCV` on robots of its own; then both
    networks are trained in paired trials, each with its own seed and its own
    randomised train/validation split, under both protocols; then on the
    paper's 50/21 grid split; then in a sensor-noise sweep beside least
    squares; then, on robots whose tyres and damping are not the nominal
    ones, trained on nominal robots against trained with randomised
    constants (the robustness section). The report compares QANN with CANN
    over the trials.

    Every finished search and trial is saved when it ends: rerunning the same
    study into the same folder skips them and writes identical
    ``trials.csv``, ``config.json`` and ``cv_results``; a killed study loses
    only the fits in flight.

    Parameters
    ----------
    preset : {"quick", "paper"}, default="quick"
        ``"quick"``: 200/100 robots, 10 trials, 1000 epochs, a 6 x 4 swarm,
        a few minutes. ``"paper"``: 1000/100 robots, 100 trials, 5000
        epochs, the paper's 50 x 100 swarm.
    out : str or path-like, default="sklearn-qann-study"
        The output folder.
    n_trials, n_train, n_val, epochs, n_particles, n_iterations : int, default=None
        Override the preset (None keeps it).
    noise_mm : float or list of float, default=None
        The noise sweep's position-noise levels in mm (preset: 0, 0.1, 1, 5).
    noise_trials : int, default=None
        Trials per noise level (at most ``n_trials``).
    robustness_robots : (int, int), default=None
        The robustness section's training and test robots per trial
        (preset: 200, 100; paper: 1000, 200).
    robustness_trials : int, default=None
        The robustness section's trials (preset: 3; paper: 5); 0 leaves the
        section out.
    learning_sizes : list of int, default=None
        The learning curve's training sizes, each at most ``n_train``
        (preset: 25, 50, 100, 200; paper: 25, 50, 100, 200, 500, 1000).
    learning_trials : int, default=None
        The learning curve's paired trials per size (preset: 3; paper: 20;
        at most ``n_trials``); 0 leaves it out.
    swarm_patience : int or None, default=None
        Every swarm stops after this many steps without an improvement of
        ``swarm_tol`` (preset: 5); 0 runs every step; the paper ran all its 100 steps, which
        at 5000 full epochs per candidate would take hours on 2 cores.
    swarm_tol : float, default=None
        The improvement that counts, in standard deviations of the targets
        (preset: 1e-4).
    search_splits : int, default=None
        0 (preset) or K >= 2: also tune the paper protocol's learning rates
        with a fitness that is the mean hold-out RMSE over K random 80/20
        splits, and run the randomised trials at those values. Its work
        adds to a folder without replacing any.
    search_seeds : int, default=None
        1 (preset) or S >= 2 (with ``search_splits``): that fitness is the
        mean over S network seeds as well as the K splits, so a learning
        rate only one seed's initial weights handle scores badly. Its work
        adds to a folder too.
    search_dtype : {"float32", "float64"}, default=None
        The precision the paper protocol's swarms train their candidates in
        (preset: float32); the trials train in float64.
    swarm_seeds : int, default=None
        Repeats of every swarm search, each with its own seeds for the
        swarm, the hold-out split and the network (preset: 2; paper: 3);
        the randomised trials run at each repeat's value.
    protocols : {"both", "paper", "standardised"} or list, default=None
        Which protocols (preset: both).
    seed : int, default=None
        The study's seed (preset: 0); every other seed derives from it.
    n_jobs : int, default=None
        Parallel fits (joblib); -1 uses every core.
    scheduler : str, default=None
        Address of a dask.distributed scheduler: the fits then run on its
        cluster through joblib's dask backend.
    fresh : bool, default=False
        Replace a study of another configuration in ``out`` (and start this
        one over) instead of refusing.
    progress : bool, default=True
        Progress bars (tqdm, on stderr) and the summary.
    echo : callable, default=print
        Where the summary lines go.

    Returns
    -------
    result : Bunch
        ``trials`` (the DataFrame of ``trials.csv``), ``searches`` (each
        search's record by its ``SearchKey``: protocol, network and the
        fitness's splits), ``comparisons`` (one dict per split, protocol and
        target), ``verdicts`` (their sentences), ``learning`` (the learning
        curve's sentences), ``learning_comparisons`` (its comparisons, one
        per protocol, size and target), ``robustness`` (the robustness section's
        sentences), ``settings`` (a ``StudySettings``), ``report`` (the path
        of report.md), ``figures`` (paths) and ``seconds``.

    Raises
    ------
    StudyError
        A bad setting, an ``out`` that is a file, or a folder holding
        another study; nothing has been written then.
    """
    # The keywords named like a setting are its overrides (None: keep).
    given = locals()
    overrides = {name: given[name] for name in SETTING_NAMES if name != "preset"}
    start = time.perf_counter()
    settings = make_settings(preset, overrides)
    out = _check_out(out)
    client = _connect(scheduler)
    _claim_folder(out, settings, fresh)
    work = os.path.join(out, "_work")
    workspace = Workspace(
        folder=work,
        store=RecordStore(os.path.join(work, "records")),
        log=ComputeLog(out, settings, n_jobs),
        n_jobs=n_jobs,
        progress=progress,
        echo=echo,
    )
    backend = (
        joblib.parallel_config(backend="dask") if client else contextlib.nullcontext()
    )
    try:
        with backend:
            searches, tasks, records, cusp = _compute(settings, workspace)
    finally:
        if client is not None:
            client.close()
    results = _write_outputs(
        out, settings, searches, tasks, records, workspace.log, cusp
    )
    seconds = time.perf_counter() - start
    if progress:
        _summarise(results, out, seconds, echo)
    return Bunch(
        trials=results.trials,
        searches=results.searches,
        comparisons=results.comparisons,
        verdicts=results.verdicts,
        robustness=results.robustness,
        learning=results.learning,
        learning_comparisons=results.learning_comparisons,
        settings=settings,
        report=os.path.join(out, "report.md"),
        figures=results.figures,
        seconds=seconds,
    )


def _write_outputs(out, settings, searches, tasks, records, log, cusp=None):
    """trials.csv, cv_results/, the figures and the report; the results."""
    trials = trials_frame(records)
    write_atomic(os.path.join(out, "trials.csv"), trials.to_csv(index=False))
    os.makedirs(os.path.join(out, "cv_results"), exist_ok=True)
    for key, s in searches.items():
        cv = pd.DataFrame(**s["cv_results"])
        path = os.path.join(out, "cv_results", f"{key.name}.csv")
        write_atomic(path, cv.to_csv(index=False))
    results = StudyResults.collect(
        settings, searches, trials, records, {}, log.invocations, cusp=cusp
    )
    figures = draw_figures(
        os.path.join(out, "figures"),
        settings,
        searches,
        trials,
        trial_details(tasks, records),
        comparisons=results.learning_comparisons,
        cusp=cusp,
    )
    results = dataclasses.replace(results, figures=figures)
    write_report(out, results)
    return results


def _summarise(results, out, seconds, echo):
    """The verdicts and findings, and where the report is."""
    echo("")
    for line in results.verdicts:
        echo(line)
    if results.learning:
        echo("\nWhere the two networks cross (the learning curve):")
        for line in results.learning:
            echo(line)
    if results.robustness:
        echo("\nRobustness to constants the identifier does not know:")
        for line in results.robustness:
            echo(line)
    echo(
        f"\nReport: {os.path.join(out, 'report.md')} (and report.html); "
        f"{len(results.records)} trial fits, {seconds:.0f} s."
    )
