"""Identify a real robot: its logged runs -> its constants, with intervals.

The second part that joins the wings (beside the study): a robot
description (:class:`RobotConfig`, a TOML file), an identifier trained on
simulated logs as noisy as the robot's (:func:`make_identifier`), its
split-conformal intervals for one run and for several runs combined, and
identifier files that are data, not code (:func:`save_identifier`,
:func:`load_identifier`). ``sklearn-qann config | reference | train |
identify`` is its command line.
"""

from ._config import ConfigError, RobotConfig, config_to_toml, load_config
from ._identifier import RobotIdentifier, make_identifier
from ._persist import IdentifierFileError, load_identifier, save_identifier
from ._plot import plot_fit

__all__ = [
    "ConfigError",
    "IdentifierFileError",
    "RobotConfig",
    "RobotIdentifier",
    "config_to_toml",
    "load_config",
    "load_identifier",
    "make_identifier",
    "plot_fit",
    "save_identifier",
]
