"""Studies that need many simulations or plans — robustness under model uncertainty, gain maps, base
placement — as batches of tasks on Dask (a LocalCluster by default, a real cluster by address)."""

from armtwin.sweep.cluster import ClusterUnreachable, dask_client
from armtwin.sweep.run import (
    GainsSummary,
    MonteCarloSummary,
    PlacementSummary,
    Sweep,
    SweepIncomplete,
    SweepOutputs,
    SweepSummary,
    gains,
    montecarlo,
    placement,
    summary,
    write_outputs,
)
from armtwin.sweep.tasks import GainRow, MonteCarloRow, Move, PlacementRow, Uncertainty, stability_margin

__all__ = ["ClusterUnreachable", "GainRow", "GainsSummary", "MonteCarloRow", "MonteCarloSummary", "Move",
           "PlacementRow", "PlacementSummary", "Sweep", "SweepIncomplete", "SweepOutputs", "SweepSummary",
           "Uncertainty", "dask_client", "gains", "montecarlo", "placement", "stability_margin", "summary",
           "write_outputs"]
