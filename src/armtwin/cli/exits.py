"""The one error wrapper of armtwin's commands: one line on stderr and the exit code. 2 when the input is wrong
(any ArmtwinError, a missing key, a file that cannot be read); 1 when the physics, the cell, the controller or
the link says no (the error types each command group names in `refused`)."""

from __future__ import annotations

import functools
import sys

import typer
from rich.console import Console

from armtwin.errors import ArmtwinError, Infeasible, SimulationDiverged

EXIT_REFUSED, EXIT_INPUT = 1, 2

#: What every command refuses with exit 1: a motion no timing keeps inside the limits, a diverging simulation.
PHYSICS_SAYS_NO = (Infeasible, SimulationDiverged)

#: The cell says no: a collision, a path the planner cannot find around the obstacles.
CELL_SAYS_NO = ("armtwin.cell.collision:CellCollision", "armtwin.cell.planner:NoPath")
#: The virtual controller stops a TP program: an alarm, a line it cannot run faithfully, a WAIT nothing satisfies.
CONTROLLER_STOPS = ("armtwin.tp.faults:ProgramFault", "armtwin.tp.faults:Deadlock")
#: The twin's gate refuses a motion, the controller refuses a point, or the link to it fails.
TWIN_SAYS_NO = ("armtwin.twin.gate:MotionRefused", "armtwin.twin.client:ControllerRefused",
                "armtwin.twin.client:LinkFailed")

err = Console(stderr=True, emoji=False, width=None if sys.stderr.isatty() else 150)

Refusal = type[Exception] | str


def error_message(exc: Exception) -> str:
    """What the user reads after `error: `: a KeyError's key without quotes, an OSError as `file: reason`."""
    if isinstance(exc, KeyError) and exc.args:
        return str(exc.args[0])
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    return str(exc)


def print_error(exc: Exception) -> None:
    """`error: message` on stderr, verbatim (no markup, no highlighting, no wrapping)."""
    err.print(f"error: {error_message(exc)}", markup=False, highlight=False, soft_wrap=True)


def loaded_types(refused: tuple[Refusal, ...]) -> tuple[type[Exception], ...]:
    """The error types of `refused`; a name 'module:Class' counts once its module is loaded (an error of a module
    nobody imported cannot have been raised), so naming a heavy package's error costs no import."""
    types = []
    for entry in refused:
        if isinstance(entry, str):
            module, name = entry.split(":")
            if module in sys.modules:
                types.append(getattr(sys.modules[module], name))
        else:
            types.append(entry)
    return tuple(types)


def exits_cleanly(refused: tuple[Refusal, ...] = ()):
    """Decorator: an error of PHYSICS_SAYS_NO or `refused` (types, or 'module:Class' names) exits 1; any other
    ArmtwinError, a KeyError or an OSError exits 2; a closed stdout (`| head`) ends quietly."""

    def decorate(command):
        @functools.wraps(command)
        def wrapper(*args, **kwargs):
            try:
                return command(*args, **kwargs)
            except BrokenPipeError:
                raise  # the reader of stdout has gone: the entry point ends quietly
            except Exception as exc:
                says_no = isinstance(exc, PHYSICS_SAYS_NO + loaded_types(refused))
                if not (says_no or isinstance(exc, (ArmtwinError, KeyError, OSError))):
                    raise
                print_error(exc)
                raise typer.Exit(EXIT_REFUSED if says_no else EXIT_INPUT) from None

        return wrapper

    return decorate
