"""Controllers of the arm: computed torque, workspace (operational-space) control, PD with gravity.

A controller holds its own dynamic model (which may differ from the plant's) and gains; `law(reference)`
turns a reference into the arrays the compiled loop evaluates each tick (simulation/kernel.py).
"""

from armtwin.control.computed_torque import ComputedTorque
from armtwin.control.gains import Gains, integral_gains, second_order_gains
from armtwin.control.pd_gravity import PDGravity, ZeroTorque
from armtwin.control.workspace import Workspace

CONTROLLERS = {"computed-torque": ComputedTorque, "workspace": Workspace, "pd-gravity": PDGravity}

__all__ = ["CONTROLLERS", "ComputedTorque", "Gains", "PDGravity", "Workspace", "ZeroTorque", "integral_gains",
           "second_order_gains"]
