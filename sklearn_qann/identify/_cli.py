"""``sklearn-qann config | reference | train | identify``: a robot's commands.

Each command is a thin shell over the identify part's functions. Bad input
(a config, a log, an identifier file) exits with status 2 and one line that
names the file and the problem, before anything is written.
"""

from __future__ import annotations

import math
import os
import sys
import time

from .._cli import CommandError, typed
from ..robot import FEATURE_KINDS

__all__ = ["CLI_COMMANDS", "add_cli_commands", "run_cli_command"]

#: The robot's commands of ``sklearn-qann``.
CLI_COMMANDS = ("config", "reference", "train", "identify")


_robots = typed(int, lambda v: v >= 10, "must be an integer >= 10")
_seed = typed(int, lambda v: v >= 0, "must be an integer >= 0")
_noise = typed(
    float, lambda v: math.isfinite(v) and v >= 0, "must be finite and >= 0 mm"
)
_confidence = typed(float, lambda v: 0 < v < 1, "must be a number in (0, 1)")


def add_cli_commands(sub):
    """Add the robot's commands to an argparse subparsers object.

    Parameters
    ----------
    sub : argparse subparsers action
        From ``parser.add_subparsers(...)`` of the package's parser.
    """
    config = sub.add_parser(
        "config",
        help="write the default robot description (TOML, commented)",
        description="Write the package's default robot description, commented, "
        "to edit for your robot.",
    )
    config.add_argument("--out", required=True, help="the TOML file to write")
    config.add_argument("--force", action="store_true", help="replace --out")

    reference = sub.add_parser(
        "reference",
        help="write the run the robot must execute (CSV)",
        description="Write the desired trajectory (t, x, y, heading, speed, "
        "curvature, yaw_rate) with the gains and constants in its header.",
    )
    reference.add_argument("--out", required=True, help="the CSV file to write")
    reference.add_argument("--config", help="robot description (TOML)")
    reference.add_argument("--force", action="store_true", help="replace --out")

    train = sub.add_parser(
        "train",
        help="train an identifier on simulated logs",
        description="Simulate robots in the config's ranges, logged as the "
        "robot logs, train the network and calibrate its intervals; print the "
        "validation RMSE and interval coverage, write the identifier file.",
    )
    train.add_argument("--out", required=True, help="the .npz file to write")
    train.add_argument("--config", help="robot description (TOML)")
    train.add_argument("--network", choices=["CANN", "QANN"], default="CANN")
    train.add_argument(
        "--robots", type=_robots, default=8000, help="training robots (8000)"
    )
    train.add_argument("--noise", type=_noise, help="log noise in mm (the config's)")
    train.add_argument(
        "--features", choices=FEATURE_KINDS, help="features (the config's)"
    )
    train.add_argument("--seed", type=_seed, default=0, help="random seed (0)")
    train.add_argument("--force", action="store_true", help="replace --out")

    identify = sub.add_parser(
        "identify",
        help="identify a robot from its logs",
        description="Estimate the constants of the robot of each log, with "
        "conformal intervals; with --same-robot, one combined estimate too.",
    )
    identify.add_argument("identifier", help="an identifier file from `train`")
    identify.add_argument(
        "logs", nargs="+", metavar="LOG", help="CSV, Parquet, bag, MCAP"
    )
    identify.add_argument("--topic", help="the bag topic holding the pose")
    identify.add_argument(
        "--time",
        choices=["auto", "header", "receive"],
        default="auto",
        help="bags: time samples by header stamps or receive times (auto: the "
        "stamps unless zero, coarse or out of order)",
    )
    identify.add_argument(
        "--align",
        action="store_true",
        help="the logs are in another frame (map, motion capture): move each "
        "onto the reference's start pose by a rigid transform",
    )
    identify.add_argument("--confidence", type=_confidence, default=0.9)
    identify.add_argument(
        "--format", choices=["table", "csv", "json"], default="table", dest="fmt"
    )
    identify.add_argument(
        "--same-robot",
        action="store_true",
        help="the logs are runs of one robot: add a combined row (one joint fit)",
    )
    identify.add_argument(
        "--no-refine",
        dest="refine",
        action="store_false",
        help="the network's estimate alone: no fit to the logged poses, no check",
    )
    identify.add_argument(
        "--plot",
        metavar="DIR",
        help="write one figure per log: the paths and the residual over time",
    )


def _check_out(path, force):
    if os.path.isdir(path):
        raise CommandError(f"{path}: is a folder, not a file.")
    if os.path.exists(path) and not force:
        raise CommandError(f"{path}: exists; pass --force to replace it.")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise CommandError(f"{path}: its folder {folder} does not exist.")


def _write_text(path, text):
    from .._utils import atomic_write

    atomic_write(path, lambda f: f.write(text), binary=False)


def _config(args):
    from ._config import load_config

    return load_config(args.config)


def cmd_config(args):
    from ._config import RobotConfig, config_to_toml

    _check_out(args.out, args.force)
    _write_text(args.out, config_to_toml(RobotConfig()))
    print(f"wrote {args.out}")


def cmd_reference(args):
    from ._reference import reference_csv

    config = _config(args)
    _check_out(args.out, args.force)
    _write_text(args.out, reference_csv(config))
    print(f"wrote {args.out}")


def cmd_train(args):
    from ._identifier import make_identifier
    from ._persist import save_identifier

    config = _config(args)
    _check_out(args.out, args.force)
    start = time.perf_counter()
    identifier = make_identifier(
        config,
        network=args.network,
        noise_mm=args.noise,
        features=args.features,
        n_robots=args.robots,
        random_state=args.seed,
        verbose=True,
    )
    identifier.set_params(n_jobs=-1).fit()
    save_identifier(identifier, args.out)
    print(_validation_text(identifier))
    print(f"wrote {args.out} ({time.perf_counter() - start:.0f} s)")


def _validation_text(identifier):
    from ._report import UNITS

    v, c = identifier.validation_, identifier.config_
    nuisances = ", ".join(c.nuisances) or "none"
    lines = [
        f"validation on {v['n_robots']} simulated robots ({identifier.network}, "
        f"{c.features} features, {c.noise_mm:g} mm noise, {c.sample_rate:g} Hz "
        f"logs; drawn per robot besides the targets: {nuisances}):"
    ]
    for label, key in (
        ("network, 1 run", ""),
        ("network, 5 runs", "_5_runs"),
        ("refined, 1 run", "_refined"),
    ):
        if "rmse" + key not in v:
            continue
        for t in identifier.targets_:
            lines.append(
                f"  {label:<16} {t:<8} RMSE {v['rmse' + key][t]:.3g} "
                f"{UNITS.get(t, '')}, 90 % intervals cover "
                f"{100 * v['coverage' + key][t]:.1f} %"
            )
    if "flagged_refined" in v:
        lines.append(
            f"  the model check flags {100 * v['flagged_refined']:.1f} % of these "
            f"in-model logs (threshold {identifier.check_threshold_:.3g})"
        )
    return "\n".join(lines)


def cmd_identify(args):
    from ._report import identify_logs, render

    rows, warnings_, notes = identify_logs(
        args.identifier,
        args.logs,
        topic=args.topic,
        time=args.time,
        align=args.align,
        confidence=args.confidence,
        same_robot=args.same_robot,
        refine=args.refine,
        plot=args.plot,
    )
    for note in notes:
        print(f"sklearn-qann identify: note: {note}", file=sys.stderr)
    for message in warnings_:
        print(f"sklearn-qann identify: warning: {message}", file=sys.stderr)
    sys.stdout.write(render(rows, args.fmt))


HANDLERS = {
    "config": cmd_config,
    "reference": cmd_reference,
    "train": cmd_train,
    "identify": cmd_identify,
}


def run_cli_command(args, parser):
    """Run a parsed robot command; input errors exit 2 with one line.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed by a parser that :func:`add_cli_commands` extended.
    parser : argparse.ArgumentParser
        Its ``exit`` reports the error.

    Returns
    -------
    status : int
        0 (errors exit through ``parser``).
    """
    from ..robot import LogError
    from ._config import ConfigError
    from ._persist import IdentifierFileError

    try:
        HANDLERS[args.command](args)
    except (CommandError, ConfigError, LogError, IdentifierFileError) as exc:
        message = " ".join(str(exc).split())  # one line
        parser.exit(2, f"{parser.prog} {args.command}: error: {message}\n")
    return 0
