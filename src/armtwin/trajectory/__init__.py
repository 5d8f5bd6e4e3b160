"""Trajectories sampled at the controller rate: joint moves, Cartesian lines and arcs with FANUC motion
semantics, multi-segment programs with FINE/CNT blending, time-optimal (TOPP-RA) and jerk-limited (ruckig)
motion, feasibility reports, and the hot-transfer planner."""

from armtwin.lazy import lazy_exports

lazy_exports(__name__, {"cartesian": ("LinearSpeed", "PathError", "arc", "line"),
                        "feasibility": ("Feasibility", "JointPeaks", "LimitCheck", "feasibility"),
                        "jerk": ("jerk_limited",),
                        "profiles": ("Trapezoid", "joint_move", "synchronized_profile", "trapezoid"),
                        "program": ("Move", "plan_program"), "topp": ("MotionBounds", "time_optimal"),
                        "quintic": ("quintic", "quintic_blend"), "trajectory": ("Trajectory", "concatenate", "times")})

__all__ = ["Feasibility", "JointPeaks", "LimitCheck", "LinearSpeed", "MotionBounds", "Move", "PathError", "Trajectory",
           "Trapezoid", "arc", "concatenate", "feasibility", "jerk_limited", "joint_move", "line", "plan_program",
           "quintic", "quintic_blend", "synchronized_profile", "time_optimal", "times", "trapezoid"]
