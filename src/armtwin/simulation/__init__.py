"""Closed-loop simulation of the arm: references, the simulator, the thesis's scenarios and metrics."""

from armtwin.simulation.metrics import TrackingMetrics, metrics
from armtwin.simulation.reference import Reference, ReferenceSample, cartesian_reference, joint_reference
from armtwin.simulation.scenarios import SCENARIOS, Path3D, PointToPoint, hold, path3d, point_to_point
from armtwin.simulation.plant import Integration, Plant, PlantState
from armtwin.simulation.simulator import Log, Sensors, Settings, simulate
from armtwin.simulation.study import Experiment, ExperimentResult, GravityMap, Mismatch, gravity_map, run_experiment

__all__ = ["Experiment", "ExperimentResult", "GravityMap", "Integration", "Log", "Mismatch", "Path3D", "Plant", "PlantState", "PointToPoint",
           "Reference", "ReferenceSample", "SCENARIOS", "Sensors", "TrackingMetrics",
           "Settings", "cartesian_reference", "gravity_map", "hold", "joint_reference", "metrics", "path3d",
           "point_to_point", "run_experiment", "simulate"]
