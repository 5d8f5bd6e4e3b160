"""`armtwin twin`: the virtual R-30iA and the client (connect, record, move, run, report).

Exit codes: 0 done; 1 the gate, the controller or the link said no (one line on stderr naming why); 2 bad
input.
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console

from armtwin.cli import parse
from armtwin.cli.exits import EXIT_REFUSED, TWIN_SAYS_NO, exits_cleanly
from armtwin.errors import InputError

app = typer.Typer(no_args_is_help=True, help="The live twin: a virtual R-30iA and the client (simple_message).")
err = Console(stderr=True, width=None if sys.stderr.isatty() else 150)
out = Console(width=None if sys.stdout.isatty() else 150)

#: Thread switch interval for the twin's processes, s: short, so a reader thread waking for a packet does not
#: wait behind a computing thread for Python's default 5 ms.
SWITCH_INTERVAL_S = 0.0005

HostOpt = typer.Option("127.0.0.1", "--host", help="controller address")
StatePortOpt = typer.Option(11002, "--state-port", help="ros_state port")
RelayPortOpt = typer.Option(11000, "--relay-port", help="ros_relay port")
RobotOpt = typer.Option(None, "--robot", help="robot name or TOML file (default: the cell's)")
CellOpt = typer.Option(None, "--cell", help="cell name or TOML file: robot, tool, payload and, for the gate, its "
                                            "obstacles and clearance (default: the thesis's)")
ZoneOpt = typer.Option([], "--zone", help="gate: keep out of this station's zone, e.g. press when it may close "
                                          "during the motion (repeatable)")
JsonOpt = typer.Option(False, "--json", help="print one JSON object")
AllowOpt = typer.Option(False, "--allow-motion", help="allow commands that move the arm (read-only without it)")
KeepOutOpt = typer.Option([], "--keep-out", help="a box no link may enter: x0,y0,z0,x1,y1,z1 in mm, WORLD (repeatable)")


def _models(robot_name: str | None, cell_name: str | None):
    """Robot, tool and a dynamics model carrying the cell's charge at the TCP."""
    from armtwin.cell import load_cell
    from armtwin.dynamics import Payload, build_dynamics
    from armtwin.model import load_robot

    cell = load_cell(cell_name)
    robot = load_robot(robot_name or cell.robot)
    tool = robot.tool(cell.tool) if cell.tool in robot.tools else None
    return cell, robot, tool, build_dynamics(robot, tool, Payload.at_tcp(cell.charge_kg, tool))


def _port(value: int, name: str) -> int:
    if not 0 <= value <= 65535:
        raise InputError(f"{name} must be a TCP port 0..65535, got {value}")
    return value


#: The state rates a virtual controller streams at, Hz, and its default: a real R-30iA's ros_state runs about 40.
STATE_RATE_HZ = (1.0, 1000.0)
DEFAULT_STATE_RATE_HZ = 40.0
#: The J speed of commanded points unless --speed says otherwise, % of the datasheet speeds.
DEFAULT_SPEED_PCT = 20.0
#: A virtual controller's power-on joints unless --start says otherwise, J1,..,J6 (deg).
DEFAULT_START_DEG = "0,0,0,0,0,0"
#: How long the first state sample may take after connecting, s (the real controller sends one every 25 ms).
FIRST_STATE_TIMEOUT_S = 2.0
#: How often a server loop looks whether SIGINT or SIGTERM came, s.
SIGNAL_POLL_S = 0.2


def virtual_settings(rate_hz: float, speed_pct: float, cnt: int | None = None) -> None:
    """Refuse a virtual controller's --rate (Hz), --speed (% of the datasheet speeds) or --cnt (0..100) outside
    what it runs."""
    parse.in_range(rate_hz, "--rate", *STATE_RATE_HZ, "Hz")
    parse.in_range(speed_pct, "--speed", 0.0, 100.0, "%", low_open=True)
    if cnt is not None:
        parse.whole_in_range(cnt, "--cnt", 0, 100, "(CNT)")


def start_inside_limits(J0: np.ndarray, robot) -> np.ndarray:
    """The power-on joints of --start, refused when they break one of the robot's limits."""
    broken = robot.limits.violations(J0)
    if broken:
        raise InputError(f"--start breaks a limit: {broken[0]}")
    return J0


@contextlib.contextmanager
def _until_signal():
    """An event set by SIGINT or SIGTERM while the block runs (the previous handlers come back after it)."""
    done = threading.Event()
    previous = {sig: signal.signal(sig, lambda *_: done.set()) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield done
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@app.command("serve")
@exits_cleanly(refused=TWIN_SAYS_NO)
def serve(
    host: str = typer.Option("127.0.0.1", "--host", help="address to bind (loopback unless told otherwise)"),
    state_port: int = StatePortOpt,
    relay_port: int = RelayPortOpt,
    rate: float = typer.Option(DEFAULT_STATE_RATE_HZ, "--rate", help="state rate, Hz (ros_state runs about 40)"),
    robot: Optional[str] = RobotOpt,
    cell: Optional[str] = CellOpt,
    start: str = typer.Option(DEFAULT_START_DEG, "--start", help="joints at power-on J1,..,J6 (deg)"),
    speed: float = typer.Option(DEFAULT_SPEED_PCT, "--speed", help="R[1]: J speed of a point with velocity 0, %"),
    cnt: int = typer.Option(50, "--cnt", help="R[2]: CNT of every point"),
    dds: bool = typer.Option(False, "--dds", help="also bridge it to ROS 2 topics over DDS (read-only; see twin up)"),
):
    """A virtual R-30iA: ros_state and ros_relay on the wire, armtwin's dynamics in real time behind it."""
    from armtwin.twin.virtual_controller import VirtualController

    virtual_settings(rate, speed, cnt)
    if dds:
        from armtwin.cli.middleware import _parts, run_stack

        parts = _parts(True, None, state_port, relay_port, rate, start, False, speed, True, False, "", False, 0, host,
                       robot, cell)
        parts.cnt = cnt
        return run_stack(parts)

    _, model, tool, dyn = _models(robot, cell)
    J0 = start_inside_limits(parse.joints_deg(start, "--start"), model)
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    vc = VirtualController(model, dyn, J0, host, _port(state_port, "--state-port"), _port(relay_port, "--relay-port"),
                           rate, speed, cnt)
    with _until_signal() as done:
        vc.start()
        print(f"ready: ros_state on {host}:{vc.state_port}, ros_relay on {host}:{vc.relay_port}, {rate:g} Hz, "
              f"{model.name}, J R[1]={speed:g}% CNT R[2]={cnt}", flush=True)
        while not done.wait(SIGNAL_POLL_S):
            pass
        vc.stop()
    print("stopped", flush=True)


@dataclass(frozen=True)
class Connected:
    """What `twin connect` saw: the latest joints (deg), the state rate (Hz), the controller's STATUS fields (None
    before the first), when the first sample came (s, session clock)."""

    joints_deg: tuple[float, ...]
    rate_hz: float
    status: dict[str, int] | None
    first_sample_s: float

    def as_dict(self) -> dict:
        return {**asdict(self), "joints_deg": list(self.joints_deg)}


@app.command("connect")
@exits_cleanly(refused=TWIN_SAYS_NO)
def connect(host: str = HostOpt, state_port: int = StatePortOpt, relay_port: int = RelayPortOpt,
            seconds: float = typer.Option(1.0, "--seconds", help="how long to listen, s"), as_json: bool = JsonOpt,
            dds: bool = typer.Option(False, "--dds", help="bridge the link to ROS 2 topics over DDS until stopped "
                                                          "(read-only; see twin up)")):
    """Check both ports: the joints, the STATUS fields and the state rate."""
    from armtwin.twin.client import RelayLink, Session

    if dds:
        from armtwin.cli.middleware import _parts, run_stack

        return run_stack(_parts(False, host, state_port, relay_port, DEFAULT_STATE_RATE_HZ, DEFAULT_START_DEG, False,
                                DEFAULT_SPEED_PCT, True, False, "", False, 0, host, None, None))

    with Session(host, _port(state_port, "--state-port")) as session:
        first = session.wait_for_state(FIRST_STATE_TIMEOUT_S)
        RelayLink(host, _port(relay_port, "--relay-port")).close()
        time.sleep(max(0.0, seconds))
        summary = session.summary(seconds)
        latest, status = session.stream.latest, session.stream.status
    result = Connected(tuple(np.degrees(latest.J).tolist()), summary.rate_hz,
                       None if status is None else {k: v for k, v in asdict(status).items()
                                                    if k not in ("comm_type", "reply_code")}, first.t_s)
    if as_json:
        print(json.dumps(result.as_dict()))
        return
    out.print(f"connected to {host}: state {state_port}, relay {relay_port}; {result.rate_hz:.1f} Hz")
    out.print("joints (deg): " + " ".join(f"{v:.3f}" for v in result.joints_deg), highlight=False)
    out.print(f"status: {result.status or 'none received yet'}", highlight=False)


def _recorder(db: Path, meta: dict, robot, tool, dyn):
    from armtwin.twin.client import Recorder
    from armtwin.twin.log import TwinLog
    from armtwin.twin.shadow import Shadow

    return Recorder(TwinLog(db, meta), Shadow(robot, tool, dyn))


def _meta(cell, robot, tool, host, state_port, relay_port) -> dict:
    return {"robot": robot.name, "tool": tool.name if tool else "none", "payload_kg": cell.charge_kg,
            "host": host, "state_port": state_port, "relay_port": relay_port,
            "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")}


@app.command("record")
@exits_cleanly(refused=TWIN_SAYS_NO)
def record(host: str = HostOpt, state_port: int = StatePortOpt, relay_port: int = RelayPortOpt,
           seconds: float = typer.Option(10.0, "--seconds", help="how long to record, s"),
           db: Path = typer.Option(..., "--db", help="SQLite file to write (appended to when it exists)"),
           robot: Optional[str] = RobotOpt, cell: Optional[str] = CellOpt, as_json: bool = JsonOpt):
    """Keep the state stream and its shadow in a SQLite log, reconnecting by itself."""
    from armtwin.twin.client import Session

    if not (np.isfinite(seconds) and seconds > 0):
        raise InputError(f"--seconds must be positive, got {seconds}")
    the_cell, model, tool, dyn = _models(robot, cell)
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    recorder = _recorder(db, _meta(the_cell, model, tool, host, state_port, relay_port), model, tool, dyn)
    with _until_signal() as done, Session(host, _port(state_port, "--state-port"), recorder) as session:
        done.wait(seconds)
        session.stream.stop()
        summary = session.summary(seconds)
    skipped = session.stream.counters.skipped_bytes
    if skipped:
        err.print(f"warning: skipped {skipped} bytes that were no simple_message packet of a known type",
                  markup=False, highlight=False)
    if as_json:
        print(json.dumps(asdict(summary)))
        return
    out.print(f"{summary.samples} samples at {summary.rate_hz:.1f} Hz, {summary.reconnects} reconnects, "
              f"longest gap {summary.max_gap_s:.3f} s -> {db}")


def _gate(model, tool, allow_motion, watchdog, max_speed, max_step, keep_out, cell_rules):
    from armtwin.conventions import mm_to_m
    from armtwin.twin.gate import Box, standard_gate

    boxes = []
    for k, text in enumerate(keep_out):
        v = parse.numbers(text, 6, f"--keep-out {k + 1} (mm)", ("x0", "y0", "z0", "x1", "y1", "z1"))
        lower, upper = np.minimum(v[:3], v[3:]), np.maximum(v[:3], v[3:])
        boxes.append(Box(f"keep-out {k + 1}", mm_to_m(lower), mm_to_m(upper)))
    if not (np.isfinite(max_step) and max_step > 0):
        raise InputError(f"--max-step must be a positive number of degrees, got {max_step}")
    return standard_gate(model, tool, allow_motion, watchdog, max_speed, np.radians(max_step), boxes, cell_rules)


def _execute(host, state_port, relay_port, robot, cell, db, points_of, speed, allow_motion, max_speed, max_step,
             keep_out, zones):
    """Open the session (and log), gate and send the points, wait for the arm; the MotionResult."""
    from armtwin.twin.client import RelayLink, Session
    from armtwin.twin.gate import MotionRefused, ReadOnly, cell_rules
    from armtwin.twin.motion import execute

    refusal = ReadOnly(allow_motion).check(None)  # before any connection: a read-only session asks nothing
    if refusal is not None:
        raise MotionRefused(refusal)
    the_cell, model, tool, dyn = _models(robot, cell)
    rules = cell_rules(the_cell, model, tool, zones)  # before connecting: building the world takes seconds
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    recorder = None if db is None else _recorder(db, _meta(the_cell, model, tool, host, state_port, relay_port),
                                                 model, tool, dyn)
    with Session(host, _port(state_port, "--state-port"), recorder) as session:
        gate = _gate(model, tool, allow_motion, session.watchdog, max_speed, max_step, keep_out, rules)
        points = points_of(session.wait_for_state(FIRST_STATE_TIMEOUT_S).J)
        relay = RelayLink(host, _port(relay_port, "--relay-port"))
        try:
            return execute(session, relay, gate, model, tool, points, speed, recorder)
        finally:
            relay.close()


MaxSpeedOpt = typer.Option(50.0, "--max-speed", help="gate: highest speed a command may ask for, %")
MaxStepOpt = typer.Option(90.0, "--max-step", help="gate: largest joint step between points, deg")
DbOpt = typer.Option(None, "--db", help="also log the motion and its shadow to this SQLite file")


def _print_result(result, as_json: bool):
    if as_json:
        print(json.dumps({"reached": result.reached, "joints": result.joints_deg, "duration_s": result.duration_s,
                          "points": result.points, "max_deviation_deg": result.max_deviation_deg}))
    else:
        out.print(f"{'reached' if result.reached else 'NOT reached'} after {result.duration_s:.2f} s, "
                  f"{result.points} point(s); joints (deg) {' '.join(f'{v:.3f}' for v in result.joints_deg)}; "
                  f"largest deviation from the model {result.max_deviation_deg:.3f} deg", highlight=False)
    if not result.reached:
        raise typer.Exit(EXIT_REFUSED)


@app.command("move")
@exits_cleanly(refused=TWIN_SAYS_NO)
def move(to: str = typer.Option(..., "--to", help="target joints J1,..,J6 (deg)"),
         speed: float = typer.Option(DEFAULT_SPEED_PCT, "--speed", help="J speed, % of the datasheet speeds"),
         allow_motion: bool = AllowOpt, host: str = HostOpt, state_port: int = StatePortOpt,
         relay_port: int = RelayPortOpt, robot: Optional[str] = RobotOpt, cell: Optional[str] = CellOpt,
         db: Optional[Path] = DbOpt, max_speed: float = MaxSpeedOpt, max_step: float = MaxStepOpt,
         keep_out: list[str] = KeepOutOpt, zone: list[str] = ZoneOpt, as_json: bool = JsonOpt):
    """One J move to the target through the gate; exit 0 only when the arm is within 0.01° of it."""
    target = parse.joints_deg(to, "--to")
    result = _execute(host, state_port, relay_port, robot, cell, db, lambda _: target[None], speed, allow_motion,
                      max_speed, max_step, keep_out, zone)
    _print_result(result, as_json)


@app.command("run")
@exits_cleanly(refused=TWIN_SAYS_NO)
def run(program: Path = typer.Argument(..., help="a TP program (.LS)"),
        io: Optional[Path] = typer.Option(None, "--io", help="I/O script (TOML) for the program's WAITs"),
        step: float = typer.Option(0.5, "--step", help="s between the points sampled from the planned motion"),
        speed: float = typer.Option(DEFAULT_SPEED_PCT, "--speed", help="J speed of every point, %"),
        allow_motion: bool = AllowOpt, host: str = HostOpt, state_port: int = StatePortOpt,
        relay_port: int = RelayPortOpt, robot: Optional[str] = RobotOpt, cell: Optional[str] = CellOpt,
        db: Optional[Path] = DbOpt, max_speed: float = MaxSpeedOpt, max_step: float = MaxStepOpt,
        keep_out: list[str] = KeepOutOpt, zone: list[str] = ZoneOpt, as_json: bool = JsonOpt):
    """A TP program's planned motion from where the arm is, sent as joint points through the gate and the
    one-point buffer."""
    from armtwin.tp.parse import parse_file
    from armtwin.twin.motion import program_points

    parsed = parse_file(program)  # before connecting: a bad file fails at once, and the parser is built
    result = _execute(host, state_port, relay_port, robot, cell, db,
                      lambda J: program_points(parsed, J, cell, io, step), speed, allow_motion, max_speed, max_step,
                      keep_out, zone)
    _print_result(result, as_json)


@app.command("report")
@exits_cleanly(refused=TWIN_SAYS_NO)
def report(file: Path = typer.Argument(..., help="a log written by twin record/move/run --db"),
           output: Path = typer.Option(Path("out"), "--out", help="folder for the PNGs and twin_report.html")):
    """Measured against the model: PNG figures and one self-contained HTML page."""
    from armtwin.model import load_robot
    from armtwin.report import html
    from armtwin.report.twin_figures import deviation_figure, joints_figure, torque_figure
    from armtwin.twin.log import read_log

    recording = read_log(file)
    s = recording.samples
    if len(s) == 0:
        raise InputError(f"{file}: the log holds no samples")
    output.mkdir(parents=True, exist_ok=True)
    stem = file.stem
    limits = load_robot(recording.meta.get("robot")).drives.torque_limit
    figures = [joints_figure(recording, output / f"{stem}_joints.png"),
               deviation_figure(recording, output / f"{stem}_deviation.png"),
               torque_figure(recording, limits, output / f"{stem}_torque.png")]
    span = float(s.t_s[-1] - s.t_s[0]) if len(s) > 1 else 0.0
    dev = np.degrees(np.nanmax(np.abs(s.deviation))) if np.isfinite(s.deviation).any() else float("nan")
    rows = [["samples", len(s)], ["span s", f"{span:.2f}"],
            ["rate Hz", f"{(len(s) - 1) / span:.1f}" if span > 0 else "-"],
            ["connections", int(s.connection.max()) + 1], ["gaps", len(recording.gaps)],
            ["longest gap s", f"{max((g[1] - g[0] for g in recording.gaps), default=0.0):.3f}"],
            ["points sent", len(recording.command_t_s)], ["largest deviation deg", f"{dev:.4f}"]]
    meta = [[k, v] for k, v in sorted(recording.meta.items())]
    page = html.page(f"twin log {file.name}", [
        ("summary", html.table(["", "value"], rows) + html.table(["meta", "value"], meta)),
        ("measured and model", html.figure(figures[0], "measured joints and the model's predicted motion")),
        ("deviation", html.figure(figures[1], "measured minus model during commanded moves")),
        ("predicted torques", html.figure(figures[2], "motor torques from inverse dynamics, fraction of the limits"))])
    page_path = output / f"{stem}_report.html"
    page_path.write_text(page, encoding="utf-8")
    for p in (*figures, page_path):
        out.print(f"wrote {p}")
