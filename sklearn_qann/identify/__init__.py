"""Identify a real robot: its logged runs -> its constants, with intervals.

The second part that joins the wings (beside the study): a robot
description (:class:`RobotConfig`, a TOML file), an identifier trained on
simulated logs as noisy as the robot's (:func:`make_identifier`), its
split-conformal intervals for one run and for several runs combined, and
identifier files that are data, not code (:func:`save_identifier`,
:func:`load_identifier`). ``sklearn-qann config | reference | train |
identify`` is its command line.
"""

# The package CLI (``sklearn-qann``) adds the robot's commands with these.
from ._cli import CLI_COMMANDS, add_cli_commands, run_cli_command
from ._config import (
    ACTUATOR_RANGES,
    DEFAULT_RANGES,
    NOMINAL_RANGES,
    NUISANCE_RANGES,
    ConfigError,
    RobotConfig,
    config_to_toml,
    load_config,
)
from ._identifier import RobotIdentifier, make_identifier
from ._persist import IdentifierFileError, load_identifier, save_identifier
from ._plot import plot_fit

__all__ = [
    "ACTUATOR_RANGES",
    "CLI_COMMANDS",
    "DEFAULT_RANGES",
    "NOMINAL_RANGES",
    "NUISANCE_RANGES",
    "ConfigError",
    "IdentifierFileError",
    "RobotConfig",
    "RobotIdentifier",
    "add_cli_commands",
    "config_to_toml",
    "load_config",
    "load_identifier",
    "make_identifier",
    "plot_fit",
    "run_cli_command",
    "save_identifier",
]
