"""Dynamics of the arm with pinocchio: inertia, Coriolis, gravity, friction, inverse and forward dynamics.

Models are built from the armtwin RobotModel (`build_dynamics`); link inertials come from FANUC's published
URDF or from the thesis's shape-based estimate (`thesis_inertials`).
"""

from armtwin.lazy import lazy_exports

lazy_exports(__name__, {"algorithms": ("aba", "coriolis_matrix", "crba", "forward_dynamics", "friction", "gravity",
                                       "inverse_dynamics", "rnea", "tcp_acceleration", "tcp_jacobian"),
                        "inertia": ("INERTIAL_SOURCES", "LinkShape", "THESIS_SHAPES", "THESIS_TOTAL_MASS_KG",
                                    "thesis_inertials", "with_inertials"),
                        "model": ("STANDARD_GRAVITY", "DynamicsModel", "Payload", "build_dynamics", "set_payload",
                                  "with_changes")})

__all__ = ["DynamicsModel", "INERTIAL_SOURCES", "LinkShape", "Payload", "STANDARD_GRAVITY", "THESIS_SHAPES", "THESIS_TOTAL_MASS_KG",
           "aba", "build_dynamics", "coriolis_matrix", "crba", "forward_dynamics", "friction", "gravity",
           "inverse_dynamics", "rnea", "set_payload", "tcp_acceleration", "tcp_jacobian", "thesis_inertials", "with_changes",
           "with_inertials"]
