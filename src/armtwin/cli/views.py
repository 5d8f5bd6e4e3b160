"""Tables and figures that more than one command prints or writes."""

from __future__ import annotations

from pathlib import Path

from rich import box
from rich.table import Table


def compact_table(title: str) -> Table:
    """A table that fits 80 columns where the boxed one would not: a rule under the header, one space between
    columns, no vertical lines (six joint values, a CONFIG and a cost take 77 columns)."""
    return Table(title=title, box=box.SIMPLE_HEAD, padding=(0, 0), pad_edge=False)


def transfer_table(title: str, s) -> Table:
    """The hot transfer (cell/transfer.py's TransferSummary) against its two baselines."""
    table = compact_table(f"{title}: hot transfer {' → '.join(s.positions)}")
    for name in ("motion", "duration s", "peak charge accel m/s²", "within the charge limit"):
        table.add_column(name, justify="right")
    rows = (("armtwin (TOPP-RA)", s.duration_s, s.peak_payload_accel_m_s2, s.feasible),
            ("TP program (J 80 % FINE, L 1500 mm/sec FINE)", s.baseline_tp_s, s.baseline_tp_peak_payload_accel_m_s2,
             s.baseline_tp_feasible),
            ("thesis (a point every 2 s)", s.baseline_thesis_s, s.baseline_thesis_peak_payload_accel_m_s2,
             s.baseline_thesis_feasible))
    for label, duration_s, accel_m_s2, ok in rows:
        table.add_row(label, f"{duration_s:.3f}", f"{accel_m_s2:.2f}", "yes" if ok else "NO")
    return table


def transfer_figure(plan, folder: Path) -> Path:
    """q, TCP speed and charge acceleration of the three transfers (report/trajectory_figures.py)."""
    from armtwin.report.trajectory_figures import motion_figure

    return motion_figure(plan.dyn, {"armtwin": plan.optimal, "TP program": plan.tp, "thesis 2 s points": plan.thesis},
                         folder / "hot_transfer.png", "hot transfer " + " → ".join(plan.summary.positions),
                         plan.summary.payload_accel_limit_m_s2)
