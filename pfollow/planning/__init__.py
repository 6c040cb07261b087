"""What a path asks of the arm, and the fastest timing the arm can give it.

:mod:`.walk` solves the joint path q(s) of a kinematic stage by continuation;
:mod:`.feasibility` sets what following it at the timing law's speed takes against the arm's
reach, singularities and limits (``pfollow plan``, and ``pfollow check``'s warnings);
:mod:`.time_optimal` is the time-optimal timing law (TOPP-RA through ``toppra``), and
:mod:`.governor` the governed law that gives way online when the torque limits bind.
"""

from .feasibility import PathPlan, PlanEvent, plan_path
from .governor import Governed
from .time_optimal import TimeOptimal, TimeOptimalProfile, solve_time_optimal
from .walk import JointPath, JointPathFunctions, walk_path

__all__ = [
    "Governed",
    "JointPath",
    "JointPathFunctions",
    "PathPlan",
    "PlanEvent",
    "TimeOptimal",
    "TimeOptimalProfile",
    "plan_path",
    "solve_time_optimal",
    "walk_path",
]
