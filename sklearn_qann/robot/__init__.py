"""Car-like robot simulator, its data sets and the least-squares baseline.

The physics that produces the study's features: a dynamic bicycle model with
linear tyres tracking a fixed path under a fixed-gain PD controller; the RMSE
profile of the tracking error is the feature vector of a robot.
"""

from ._controller import PDController
from ._datasets import draw_robots, make_paper_splits, make_robot_dataset
from ._features import FEATURE_KINDS, feature_names
from ._frames import align_log, start_offset
from ._identification import (
    identify_least_squares,
    least_squares_from_log,
    smoothing_window,
)
from ._logs import LogError, read_log, write_log
from ._params import ZERO_ALLOWED, RobotParams, param_descriptions, param_units
from ._poses import ClosedLoopRun
from ._profile import log_from_simulation, log_profiles, tracking_error_profile
from ._simulator import (
    CarLikeRobotSimulator,
    SimulationResult,
    reference_steps,
    simulate,
)
from ._smoothing import choose_smoothing
from ._trajectories import Arc, FigureEight, LaneChange, Line, Path, default_path

__all__ = [
    "FEATURE_KINDS",
    "ZERO_ALLOWED",
    "Arc",
    "CarLikeRobotSimulator",
    "ClosedLoopRun",
    "FigureEight",
    "LaneChange",
    "Line",
    "LogError",
    "PDController",
    "Path",
    "RobotParams",
    "SimulationResult",
    "align_log",
    "choose_smoothing",
    "default_path",
    "draw_robots",
    "feature_names",
    "identify_least_squares",
    "least_squares_from_log",
    "log_from_simulation",
    "log_profiles",
    "make_paper_splits",
    "make_robot_dataset",
    "param_descriptions",
    "param_units",
    "read_log",
    "reference_steps",
    "simulate",
    "smoothing_window",
    "start_offset",
    "tracking_error_profile",
    "write_log",
]
