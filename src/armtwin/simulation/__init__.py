"""Closed-loop simulation of the arm: references, the simulator, the thesis's scenarios and metrics."""
