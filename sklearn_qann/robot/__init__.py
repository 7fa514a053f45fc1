"""Car-like robot simulator, its data sets and the least-squares baseline.

The physics that produces the study's features: a dynamic bicycle model with
linear tyres tracking a fixed path under a fixed-gain PD controller; the RMSE
profile of the tracking error is the feature vector of a robot.
"""

from ._controller import PDController
from ._datasets import make_paper_splits, make_robot_dataset
from ._identification import identify_least_squares
from ._params import RobotParams
from ._simulator import CarLikeRobotSimulator, SimulationResult, simulate
from ._trajectories import Arc, FigureEight, LaneChange, Line, Path, default_path

__all__ = [
    "Arc",
    "CarLikeRobotSimulator",
    "FigureEight",
    "LaneChange",
    "Line",
    "PDController",
    "Path",
    "RobotParams",
    "SimulationResult",
    "default_path",
    "identify_least_squares",
    "make_paper_splits",
    "make_robot_dataset",
    "simulate",
]
