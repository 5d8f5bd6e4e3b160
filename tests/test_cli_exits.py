"""The one error wrapper of the CLI: which error exits 2 (the input), which exits 1 (the physics, the cell, the
controller, the link say no), and the one line each prints."""

from __future__ import annotations

import sys

import pytest
import typer

from armtwin.cli.exits import (
    CELL_SAYS_NO,
    CONTROLLER_STOPS,
    EXIT_INPUT,
    EXIT_REFUSED,
    TWIN_SAYS_NO,
    exits_cleanly,
    loaded_types,
)
from armtwin.errors import ArmtwinError, Infeasible, InputError, SimulationDiverged


def outcome(exc: BaseException, refused=()) -> int:
    """The exit code `exits_cleanly(refused)` gives a command that raises `exc`."""

    @exits_cleanly(refused=refused)
    def command():
        raise exc

    with pytest.raises(typer.Exit) as done:
        command()
    return done.value.exit_code


class LinkDown(ArmtwinError):
    """An error type of this test module, named as 'module:Class' like the heavy packages' errors."""


@pytest.mark.parametrize("exc, code", [(InputError("--speed must be in [1, 100] %"), EXIT_INPUT),
                                       (KeyError("no tool 'x'"), EXIT_INPUT),
                                       (FileNotFoundError(2, "No such file or directory", "a.LS"), EXIT_INPUT),
                                       (ArmtwinError("anything else of armtwin's"), EXIT_INPUT),
                                       (Infeasible("the path leaves the workspace"), EXIT_REFUSED),
                                       (SimulationDiverged(0.5, "lower --omega"), EXIT_REFUSED)])
def test_input_exits_2_and_the_physics_saying_no_exits_1(exc, code, capsys):
    assert outcome(exc) == code
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")


def test_the_messages_name_a_key_without_quotes_and_a_file_with_its_reason(capsys):
    outcome(KeyError("no tool 'x' in the robot file"))
    outcome(FileNotFoundError(2, "No such file or directory", "a.LS"))
    outcome(InputError("[red]not markup[/red] :smile:"))
    assert capsys.readouterr().err.splitlines() == ["error: no tool 'x' in the robot file",
                                                     "error: a.LS: No such file or directory",
                                                     "error: [red]not markup[/red] :smile:"]


def test_a_named_type_refuses_once_its_module_is_loaded():
    name = f"{__name__}:LinkDown"
    assert loaded_types((name, Infeasible)) == (LinkDown, Infeasible)
    assert loaded_types(("armtwin.no_such_module:Thing",)) == ()
    assert outcome(LinkDown("dropped"), refused=(name,)) == EXIT_REFUSED
    assert outcome(LinkDown("dropped")) == EXIT_INPUT


def test_every_named_refusal_is_an_armtwin_error_of_its_module():
    import importlib

    for entry in CELL_SAYS_NO + CONTROLLER_STOPS + TWIN_SAYS_NO:
        module, name = entry.split(":")
        assert issubclass(getattr(importlib.import_module(module), name), ArmtwinError)
        assert module in sys.modules and loaded_types((entry,))


def test_a_closed_stdout_and_a_bug_are_not_turned_into_exit_codes():
    @exits_cleanly()
    def reader_gone():
        raise BrokenPipeError()

    @exits_cleanly()
    def bug():
        raise ZeroDivisionError()

    with pytest.raises(BrokenPipeError):
        reader_gone()
    with pytest.raises(ZeroDivisionError):
        bug()


def test_an_exit_the_command_chose_passes_through():
    @exits_cleanly(refused=CELL_SAYS_NO)
    def verdict():
        raise typer.Exit(EXIT_REFUSED)

    with pytest.raises(typer.Exit) as done:
        verdict()
    assert done.value.exit_code == EXIT_REFUSED


def test_a_part_that_cannot_start_exits_1_not_as_bad_input():
    """`twin up` on a port another socket holds: the link failed (exit 1), one line naming why."""
    import socket
    import subprocess

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = subprocess.run([sys.executable, "-m", "armtwin", "twin", "up", "--state-port", str(port),
                               "--relay-port", "0"], capture_output=True, text=True, timeout=120)
    assert done.returncode == EXIT_REFUSED and done.stdout == ""
    # A first run on a fresh install announces the kernels it compiles before it fails; those lines aside,
    # the failure is one line.
    said = [line for line in done.stderr.splitlines() if not line.startswith("armtwin: compiling")]
    assert len(said) == 1 and said[0].startswith("error: ") and "in use" in said[0]
