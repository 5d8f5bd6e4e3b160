"""Figures of the cell's process: the cycle's Gantt chart with its critical path, the charge's cooling, the
transfer's speed-acceleration-temperature trade-off, and the line's output against the robot's cycle time."""

from __future__ import annotations

from pathlib import Path

from armtwin.report.canvas import GRID_ALPHA, label_axes, new_figure, save_png

KIND_COLOURS = {"motion": "#4C72B0", "dwell": "#8C8C8C", "wait": "#F2F2F2", "station": "#55A868"}


def gantt_figure(cycle, path: Path) -> Path:
    """One row per resource (robot, its gripper change apart, then the stations), the critical path in red."""
    rows = []
    for a in cycle.activities:
        row = "robot: gripper change" if a.resource == "robot" and a.program == "GRIP_CHG" else a.resource
        if row not in rows:
            rows.append(row)
    critical = {(a.resource, a.name, round(a.start_s, 9)) for a in cycle.critical_path}
    fig, ax = new_figure((11, 0.6 * len(rows) + 1.8))
    span = max(a.end_s for a in cycle.activities)
    char_s = span / 150.0  # about one character of the 7-point labels
    for a in cycle.activities:
        row = "robot: gripper change" if a.resource == "robot" and a.program == "GRIP_CHG" else a.resource
        y = len(rows) - 1 - rows.index(row)
        on_path = (a.resource, a.name, round(a.start_s, 9)) in critical
        ax.barh(y, a.duration_s, left=a.start_s, height=0.6, color=KIND_COLOURS.get(a.kind, "#55A868"),
                edgecolor="red" if on_path else "#444", linewidth=1.6 if on_path else 0.4)
        if a.resource != "robot" and a.duration_s > char_s * (len(a.name) + 2):
            ax.text(a.start_s + a.duration_s / 2, y, a.name, ha="center", va="center", fontsize=7)
    for a in cycle.critical_path:
        row = "robot: gripper change" if a.resource == "robot" and a.program == "GRIP_CHG" else a.resource
        y = len(rows) - 1 - rows.index(row)
        ax.plot([a.start_s, a.end_s], [y + 0.38, y + 0.38], color="red", lw=2)
    ax.set_yticks(range(len(rows)), list(reversed(rows)))
    ax.set_xlabel("time in the cycle (s)")
    ax.set_title(f"one cycle, {cycle.cycle_time_s:.2f} s: motion (blue), timed WAIT (grey), WAIT on a signal "
                 "(white), stations (green); critical path in red", fontsize=9)
    ax.set_xlim(0, span * 1.01)
    ax.grid(axis="x", alpha=GRID_ALPHA)
    return save_png(fig, path)


def charge_temperature_figure(charge, path: Path) -> Path:
    """Mean and skin temperature from the grip to the press closed, the minimum and the phases."""
    c = charge.cooling
    fig, axes = new_figure((9, 6), 2, 1, sharex=True)
    axes[0].plot(c.t_s, c.temperature_C, label=f"mean (lumped), {charge.at_close_C:.1f} °C at close")
    axes[0].plot(c.t_s, c.surface_temperature_C, label=f"skin (semi-infinite), {charge.surface_at_close_C:.1f} °C at close")
    axes[0].axhline(charge.min_close_temperature_C, color="red", lw=0.9,
                    label=f"minimum at close {charge.min_close_temperature_C:g} °C")
    axes[0].set_ylabel("charge temperature (°C)")
    axes[0].legend(fontsize=8)
    axes[1].plot(c.t_s, c.h_air_W_m2K, color="C2")
    axes[1].set_ylabel("h, upper face (W/m² K)\nconvection + radiation")
    axes[1].set_xlabel("time from the grip in the oven buffer (s)")
    for ax in axes:
        ax.axvline(charge.release_s - charge.grip_s, color="#888", ls="--", lw=0.8)
        ax.grid(alpha=GRID_ALPHA)
    axes[0].set_title(f"the charge from the grip to the press closed (released in the mould at "
                      f"{charge.release_s - charge.grip_s:.2f} s); budget {'over an hour' if charge.budget_s is None else f'{charge.budget_s:.1f} s'}", fontsize=9)
    return save_png(fig, path)


def tradeoff_figure(tradeoff, path: Path) -> Path:
    """Transfer time and temperature at close against the charge's peak acceleration."""
    pts = tradeoff.points
    fig, ax = new_figure((8, 4.6))
    accel = [p.peak_accel_m_s2 for p in pts]
    ax.plot(accel, [p.duration_s for p in pts], "o-", color="C0", label="transfer time")
    ax.axvline(tradeoff.accel_limit_m_s2, color="red", lw=0.9, label=f"charge limit {tradeoff.accel_limit_m_s2:g} m/s²")
    label_axes(ax, "peak charge acceleration (m/s²)", "transfer time (s)",
          "the hot transfer: speed against acceleration against temperature (TOPP-RA at each limit)", title_size=9)
    ax.yaxis.label.set_color("C0")
    right = ax.twinx()
    right.plot(accel, [p.surface_close_temperature_C for p in pts], "s-", color="C3", label="skin at close")
    right.plot(accel, [p.close_temperature_C for p in pts], "^-", color="C1", label="mean at close")
    right.axhline(tradeoff.min_close_temperature_C, color="C3", ls=":", lw=0.9)
    right.set_ylabel("temperature at press close (°C)", color="C3")
    lines = ax.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    ax.legend(lines, [h.get_label() for h in lines], fontsize=8, loc="center right")
    return save_png(fig, path)


def line_figure(sweep, nominal_cycle_s: float, path: Path) -> Path:
    """The line's output against the robot-press cycle time."""
    fig, ax = new_figure((8, 4.2))
    ax.plot([c for c, _ in sweep], [p for _, p in sweep], "o-")
    ax.axvline(nominal_cycle_s, color="#888", ls="--", lw=0.9, label=f"the cell's cycle, {nominal_cycle_s:.1f} s")
    label_axes(ax, "robot-press cycle time (s), the robot's own times scaled", "line output (good parts / h)",
          "the line's output against the robot's cycle time (SimPy, one shift)", {"fontsize": 8}, title_size=9)
    return save_png(fig, path)


def clearance_figure(clearance, path: Path) -> Path:
    """The smallest clearance of each motion line against time, the cell's clearance and contact."""
    fig, ax = new_figure((11, 3.8))
    for m in clearance.motions:
        colour = "C0" if m.clearance.keeps(clearance.clearance_m) else "red"
        end = max(m.end_s, m.start_s + 0.05)
        ax.plot([m.start_s, end], [m.clearance.min_clearance_m * 1000.0] * 2, color=colour, lw=3,
                solid_capstyle="butt")
    ax.axhline(clearance.clearance_m * 1000.0, color="red", ls="--", lw=0.9,
               label=f"the cell's clearance {clearance.clearance_m * 1000:g} mm")
    ax.axhline(0.0, color="black", lw=0.8)
    closest = clearance.closest
    c = closest.clearance
    ax.annotate(f"{c.min_clearance_m * 1000:.1f} mm, {' / '.join(c.pair)}\n{closest.program} line "
                f"{closest.line}", (closest.start_s, c.min_clearance_m * 1000.0), xytext=(10, 25),
                textcoords="offset points", fontsize=8, arrowprops={"arrowstyle": "->"})
    label_axes(ax, "time in the cycle (s)", "min clearance (mm)",
          "clearance along the cycle: each motion line's closest approach (exact, on the meshes)", {"fontsize": 8},
          title_size=9)
    return save_png(fig, path)
