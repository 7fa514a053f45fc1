"""``sklearn-qann study`` / ``python -m sklearn_qann study``: a thin CLI.

Every option maps to a :func:`~sklearn_qann.study.run_study` argument. Bad
input exits with status 2 and one line naming the option and the value,
before anything is written.
"""

from __future__ import annotations

import argparse
import os
import sys

from .._cli import OneLineParser
from ..identify import CLI_COMMANDS, add_cli_commands, run_cli_command
from ._config import PRESETS, StudyError
from ._pipeline import PROTOCOLS
from ._run import run_study


def _integer(low):
    """An argparse type: an integer >= ``low``."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be an integer >= {low}, got {text!r}"
            ) from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
        return value

    return parse


def _jobs(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if value == 0:
        raise argparse.ArgumentTypeError("must not be 0 (-1 uses every core)")
    return value


def _noise(text):
    levels = []
    for part in text.split(","):
        try:
            value = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be comma-separated numbers in mm, got {text!r}"
            ) from None
        if not value >= 0 or value == float("inf"):
            raise argparse.ArgumentTypeError(
                f"must be finite and >= 0 mm, got {text!r}"
            )
        levels.append(value)
    return levels


#: The option of each setting a StudyError may name.
_FLAGS = {
    "out": "--out",
    "n_trials": "--trials",
    "seed": "--seed",
    "noise_mm": "--noise",
    "protocols": "--protocol",
    "preset": "--preset",
    "scheduler": "--scheduler",
    "search_splits": "--search-splits",
    "swarm_seeds": "--swarm-seeds",
    "search_seeds": "--search-seeds",
}


def build_parser():
    parser = OneLineParser(
        prog="sklearn-qann",
        description="Identify robot mass and inertia with QANN and CANN: run the "
        "study of Numbi, Fazilat & Zioui (2025) and write its report (study), or "
        "identify your own robot from its logs (config, reference, train, "
        "identify).",
    )
    sub = parser.add_subparsers(dest="command", parser_class=OneLineParser)
    study = sub.add_parser(
        "study",
        help="run the study and write its report",
        description="Run the QANN vs CANN study and write report.md, report.html, "
        "trials.csv, config.json, cv_results/ and figures/ into --out. Rerunning "
        "into the same folder resumes it.",
    )
    study.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default="quick",
        help="quick (default, a few minutes) or paper (the paper's settings)",
    )
    study.add_argument(
        "--trials", type=_integer(1), help="trials per network and protocol"
    )
    study.add_argument(
        "--n-jobs", type=_jobs, default=-1, help="parallel fits (default -1: all cores)"
    )
    study.add_argument(
        "--out",
        default="sklearn-qann-study",
        help="output folder (default %(default)s)",
    )
    study.add_argument(
        "--noise",
        type=_noise,
        help="noise sweep levels in mm, comma-separated (default 0,0.1,1,5)",
    )
    study.add_argument(
        "--protocol",
        choices=[*PROTOCOLS, "both"],
        default="both",
        help="paper (raw data, gd), standardised (scaled, L-BFGS) or both",
    )
    study.add_argument("--seed", type=_integer(0), help="the study's seed (default 0)")
    study.add_argument(
        "--search-splits",
        type=_integer(2),
        metavar="K",
        help="also tune the paper protocol's learning rates on the mean "
        "hold-out RMSE over K splits (a fitness less fragile than the "
        "paper's one split), with trials at the values found",
    )
    study.add_argument(
        "--search-seeds",
        type=_integer(1),
        metavar="S",
        help="with --search-splits: average that fitness over S network seeds too",
    )
    study.add_argument(
        "--swarm-seeds",
        type=_integer(1),
        metavar="K",
        help="repeat every swarm search with K seeds (preset: quick 2, paper 3)",
    )
    study.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a dask.distributed scheduler to run the fits on",
    )
    study.add_argument(
        "--fresh",
        action="store_true",
        help="replace a different study found in --out instead of refusing",
    )
    add_cli_commands(sub)
    return parser


def console_main():
    """The ``sklearn-qann`` script and ``python -m sklearn_qann``: :func:`main`.

    After ``identify`` the process ends without the interpreter's teardown
    (numba's compiler and SciPy take 0.8 s of a few seconds to unload):
    its output is flushed and every file it wrote is closed by then.
    """
    code = main()
    if sys.argv[1:2] == ["identify"]:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code or 0)
    return code


def main(argv=None):
    """Entry point of ``sklearn-qann`` and ``python -m sklearn_qann``."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0].startswith("-") and argv[0] not in ("-h", "--help"):
        argv = ["study", *argv]  # the study is the default command
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command in CLI_COMMANDS:
        return run_cli_command(args, parser)
    try:
        run_study(
            args.preset,
            out=args.out,
            n_trials=args.trials,
            noise_mm=args.noise,
            protocols=args.protocol,
            seed=args.seed,
            search_splits=args.search_splits,
            swarm_seeds=args.swarm_seeds,
            search_seeds=args.search_seeds,
            n_jobs=args.n_jobs,
            scheduler=args.scheduler,
            fresh=args.fresh,
        )
    except StudyError as exc:
        flag = _FLAGS.get(exc.setting)
        message = str(exc) if flag is None else f"argument {flag}: {exc}"
        parser.exit(2, f"{parser.prog} study: error: {message}\n")
    return 0
