"""Simulated workcell for the shape-control phase (issue 9); ``planner`` never imports it.

A finite-element sponge (compressible neo-Hookean, plane strain, P1 triangles meshed by
``triangle``, assembled on scikit-fem's geometry, Newton with load increments), three
rigid round Barrett fingertips with penalty contact and Coulomb friction by return
mapping, a weak palm support, rendered Kinect frames of the deformed state, the
project's contour error and the open-loop reference.
"""

from experiments.sim.camera import WorkcellCamera
from experiments.sim.figure import FIGURE_NAME, write_figure
from experiments.sim.material import Foam
from experiments.sim.mesh import SpongeMesh, mesh_contour
from experiments.sim.openloop import OpenLoopResult, best_open_loop
from experiments.sim.solver import SimulationError, SolverOptions
from experiments.sim.workcell import SimState, SimulatedHand, Workcell
from planner.control import contour_error, error_reduction

__all__ = [
    "FIGURE_NAME",
    "Foam",
    "OpenLoopResult",
    "SimState",
    "SimulatedHand",
    "SimulationError",
    "SolverOptions",
    "SpongeMesh",
    "Workcell",
    "WorkcellCamera",
    "best_open_loop",
    "contour_error",
    "error_reduction",
    "mesh_contour",
    "write_figure",
]
