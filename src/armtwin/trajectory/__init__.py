"""Trajectories sampled at the controller rate: joint moves, Cartesian lines and arcs with FANUC motion
semantics, multi-segment programs with FINE/CNT blending, time-optimal (TOPP-RA) and jerk-limited (ruckig)
motion, feasibility reports, and the hot-transfer planner."""

from armtwin.trajectory.cartesian import LinearSpeed, PathError, arc, line
from armtwin.trajectory.feasibility import Feasibility, JointPeaks, LimitCheck, feasibility
from armtwin.trajectory.jerk import jerk_limited
from armtwin.trajectory.profiles import Trapezoid, joint_move, synchronized_profile, trapezoid
from armtwin.trajectory.program import Move, plan_program
from armtwin.trajectory.topp import MotionBounds, time_optimal
from armtwin.trajectory.quintic import quintic, quintic_blend
from armtwin.trajectory.trajectory import Trajectory, concatenate, times

__all__ = ["Feasibility", "JointPeaks", "LimitCheck", "LinearSpeed", "MotionBounds", "Move", "PathError", "Trajectory", "Trapezoid", "arc", "concatenate",
           "feasibility", "jerk_limited", "joint_move", "line", "plan_program", "quintic", "quintic_blend",
           "synchronized_profile", "time_optimal", "times", "trapezoid"]
