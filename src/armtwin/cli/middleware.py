"""`armtwin twin up` (the twin and its faces in one process) and `armtwin view` (the browser pendant).

Both run until SIGINT or SIGTERM, print one line per part saying where it listens, then one line with
`ready`, and `stopped` after the one shutdown. Exit 2 for bad input, 1 when a part could not start.
"""

from __future__ import annotations

import sys
from typing import Optional

import typer

from armtwin.cli import parse
from armtwin.cli.exits import TWIN_SAYS_NO, exits_cleanly
from armtwin.cli.twin import (
    DEFAULT_SPEED_PCT,
    DEFAULT_START_DEG,
    DEFAULT_STATE_RATE_HZ,
    SIGNAL_POLL_S,
    SWITCH_INTERVAL_S,
    _models,
    _port,
    _until_signal,
    start_inside_limits,
    virtual_settings,
)
from armtwin.errors import InputError

DEFAULT_OPCUA = "opc.tcp://127.0.0.1:4840"


def run_stack(parts) -> None:
    """Start the parts, print where each listens and `ready`, wait for a signal, stop them all."""
    from armtwin.twin.client import LinkFailed
    from armtwin.twin.stack import Stack

    models = _models(parts.robot, parts.cell)
    if parts.J0 is not None:
        start_inside_limits(parts.J0, models[1])
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    stack = Stack(parts, models)
    with _until_signal() as done:
        try:
            lines = stack.start()
        except OSError as exc:  # a port in use: a part could not start, which is no input error (exit 1)
            raise LinkFailed(str(exc)) from None
        for line in lines:
            print(line, flush=True)
        print("ready", flush=True)
        while not done.wait(SIGNAL_POLL_S):
            pass
        stack.stop()
    print("stopped", flush=True)


def _parts(virtual: bool, connect: Optional[str], state_port: int, relay_port: int, rate: float, start: str,
           allow_motion: bool, speed: float, dds: bool, opcua: bool, opcua_endpoint: str, view: bool, view_port: int,
           host: str, robot: Optional[str], cell: Optional[str], view_port_option: str = "--view-port"):
    from armtwin.twin.stack import Parts

    if connect is not None and virtual:
        raise InputError("--virtual and --connect exclude each other")
    virtual_settings(rate, speed)
    if opcua and not opcua_endpoint.startswith("opc.tcp://"):
        raise InputError(f"--opcua-endpoint must start with opc.tcp://, got {opcua_endpoint!r}")
    return Parts(virtual=connect is None, host=connect or host, state_port=_port(state_port, "--state-port"),
                 relay_port=_port(relay_port, "--relay-port"), rate_hz=rate,
                 J0=parse.joints_deg(start, "--start") if connect is None else None, allow_motion=allow_motion,
                 speed_pct=speed, dds=dds, opcua=opcua_endpoint if opcua else None,
                 view_port=_port(view_port, view_port_option) if view else None, cell=cell, robot=robot)


VirtualOpt = typer.Option(False, "--virtual", help="run a virtual R-30iA in this process (the default)")
ConnectOpt = typer.Option(None, "--connect", help="a controller's address instead of the virtual one")
StatePortOpt = typer.Option(11002, "--state-port", help="ros_state port (0: a free one for the virtual controller)")
RelayPortOpt = typer.Option(11000, "--relay-port", help="ros_relay port (0: a free one for the virtual controller)")
RateOpt = typer.Option(DEFAULT_STATE_RATE_HZ, "--rate", help="virtual controller: state rate, Hz")
StartOpt = typer.Option(DEFAULT_START_DEG, "--start", help="virtual controller: joints at power-on J1,..,J6 (deg)")
AllowOpt = typer.Option(False, "--allow-motion", help="let DDS, OPC UA and the view move the arm (through the gate)")
SpeedOpt = typer.Option(DEFAULT_SPEED_PCT, "--speed", help="J speed of commanded points, % of the datasheet speeds")
OpcEndpointOpt = typer.Option(DEFAULT_OPCUA, "--opcua-endpoint", help="OPC UA endpoint to serve")
ViewPortOpt = typer.Option(8080, "--view-port", help="port of the browser pendant (0: a free one)")
BindOpt = typer.Option("127.0.0.1", "--host", help="address the virtual controller and the view bind")
RobotOpt = typer.Option(None, "--robot", help="robot name or TOML file (default: the cell's)")
CellOpt = typer.Option(None, "--cell", help="cell name or TOML file (default: the thesis's)")


@exits_cleanly(refused=TWIN_SAYS_NO)
def up(virtual: bool = VirtualOpt, connect: Optional[str] = ConnectOpt,
       dds: bool = typer.Option(False, "--dds", help="ROS 2 topics over DDS (loopback unless CYCLONEDDS_URI)"),
       opcua: bool = typer.Option(False, "--opcua", help="an OPC UA server with the OPC 40010 Robotics model"),
       view: bool = typer.Option(False, "--view", help="the browser 3-D pendant"),
       state_port: int = StatePortOpt, relay_port: int = RelayPortOpt, rate: float = RateOpt, start: str = StartOpt,
       allow_motion: bool = AllowOpt, speed: float = SpeedOpt, opcua_endpoint: str = OpcEndpointOpt,
       view_port: int = ViewPortOpt, host: str = BindOpt, robot: Optional[str] = RobotOpt,
       cell: Optional[str] = CellOpt):
    """The twin and the chosen faces in one process, with one shutdown (SIGINT or SIGTERM)."""
    run_stack(_parts(virtual, connect, state_port, relay_port, rate, start, allow_motion, speed, dds, opcua,
                     opcua_endpoint, view, view_port, host, robot, cell))


@exits_cleanly(refused=TWIN_SAYS_NO)
def view(connect: Optional[str] = ConnectOpt, port: int = typer.Option(8080, "--port", help="port (0: a free one)"),
         allow_motion: bool = typer.Option(False, "--allow-motion",
                                           help="with --connect: let the pendant move the real arm (through the gate)"),
         state_port: int = StatePortOpt, relay_port: int = RelayPortOpt, rate: float = RateOpt, start: str = StartOpt,
         speed: float = SpeedOpt, host: str = BindOpt, robot: Optional[str] = RobotOpt, cell: Optional[str] = CellOpt):
    """The browser 3-D pendant: on a virtual R-30iA (its jog moves the simulated arm), or on a controller with
    --connect (read-only unless --allow-motion)."""
    run_stack(_parts(False, connect, state_port, relay_port, rate, start, allow_motion or connect is None, speed,
                     False, False, DEFAULT_OPCUA, True, port, host, robot, cell, "--port"))
