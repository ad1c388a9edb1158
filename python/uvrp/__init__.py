"""uvrp: collaborative payload transport with drone swarms.

Plan which drones carry which payloads in which order (the under-capacitated vehicle
routing problem), evaluate plans exactly, and compare solvers.
"""

from .errors import ProblemError, SolutionError, UvrpError
from .evaluation import DEFAULT_MU, DroneReport, Evaluation, MissionReport, Objective, evaluate
from .generate import generate
from .io import read_problem, read_solution, write_problem, write_solution
from .model import Drone, Mission, Problem, Solution
from .result import Progress, Result
from .solve import DEFAULT_SOLVER, SOLVERS, default_params, solve

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_MU", "DEFAULT_SOLVER", "SOLVERS", "Drone", "DroneReport", "Evaluation", "Mission",
    "MissionReport", "Objective", "Problem", "ProblemError", "Progress", "Result", "Solution",
    "SolutionError", "UvrpError", "default_params", "evaluate", "generate", "read_problem",
    "read_solution", "solve", "write_problem", "write_solution",
]
