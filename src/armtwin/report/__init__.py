"""Figures and reports from kinematics, logs and metrics."""
