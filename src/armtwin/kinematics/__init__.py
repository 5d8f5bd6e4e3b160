"""Kinematics of the arm: FK, closed-form IK with CONFIG strings, Jacobian. Pure functions of (model, joints)."""

from armtwin.kinematics.config import Config, config_of, configs_of
from armtwin.kinematics.fk import LINK_FRAMES, faceplate, fk, link_frames
from armtwin.kinematics.ik import Solution, Solutions, faceplate_target, ik, ik_batch, ik_branches
from armtwin.kinematics.jacobian import (
    inverse_condition,
    jacobian,
    manipulability,
    singularity_distances,
    static_torques,
    tcp_twist,
)

__all__ = ["Config", "LINK_FRAMES", "Solution", "Solutions", "config_of", "configs_of", "faceplate",
           "faceplate_target", "fk", "ik", "ik_batch", "ik_branches", "inverse_condition", "jacobian",
           "link_frames", "manipulability", "singularity_distances", "static_torques", "tcp_twist"]
