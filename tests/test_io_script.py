"""The I/O script's signal and port parsers (tp/io_script.py) and the cell's named signals that use them."""

from dataclasses import replace

import pytest

from armtwin.cell import load_cell
from armtwin.cell.cell_io import load_cell_io
from armtwin.cell.programs import default_io_path
from armtwin.errors import InputError
from armtwin.tp.io_script import parse_port, parse_signal


@pytest.mark.parametrize("text, port", [("DI[100]", ("DI", 100)), (" GO[3] ", ("GO", 3)), ("F[1]", ("F", 1))])
def test_a_port_reads_as_its_name_and_number(text, port):
    assert parse_port(text, "here") == port
    assert parse_signal(f"{text}=ON", "here") == (*port, 1.0)  # an assignment's port is the same port


@pytest.mark.parametrize("text, value", [("DO[7]=OFF", 0.0), ("GI[3] = 7", 7.0), ("AO[2]=-1.5", -1.5)])
def test_a_signal_assignment_reads_its_value(text, value):
    assert parse_signal(text, "here")[2] == value


@pytest.mark.parametrize("text, message", [
    ("DI[100]=ON", "here: 'DI\\[100\\]=ON' is not a signal like DI\\[100\\] or GI\\[3\\]$"),
    ("DI100", "here: 'DI100' is not a signal like"),
    (101, "here: 101 is not a signal like"),
    ("XX[1]", "here: XX is not an I/O port \\(DI, DO, "),
    ("DI[0]", "here: DI\\[0\\]: I/O numbers start at 1$"),
])
def test_a_bad_port_says_what_is_wrong(text, message):
    with pytest.raises(InputError, match=message):
        parse_port(text, "here")


@pytest.mark.parametrize("text, message", [
    ("DI[100]", "here: 'DI\\[100\\]' is not a signal assignment like DI\\[100\\]=ON or GI\\[3\\]=7$"),
    ("DI[100]=MAYBE", "here: 'DI\\[100\\]=MAYBE' is not a signal assignment like"),
    ("XX[1]=ON", "here: XX is not an I/O port \\(DI, DO, "),
    ("DI[0]=ON", "here: DI\\[0\\]: I/O numbers start at 1$"),
])
def test_a_bad_assignment_keeps_its_messages(text, message):
    with pytest.raises(InputError, match=message):
        parse_signal(text, "here")


def test_the_cells_named_signals_are_the_stations_roles_or_read_as_ports(tmp_path):
    cell = load_cell()
    io = load_cell_io(cell, default_io_path())
    assert io.signal("mould_closed") == ("DI", 101) and io.signal("charge_gripper") == ("DO", 1)
    assert io.signal("oven_door_open") == ("DI", 106) and io.signal("conveyor_running") == ("DI", 107)
    script = tmp_path / "io.toml"
    script.write_text('[signals]\npress_busy = "DI[100]"\n', encoding="utf-8")
    with pytest.raises(InputError, match=r"io.toml: signals.press_busy: the station press of .* names it "
                                         r"\(busy = DI\[100\]\); remove it from the script"):
        load_cell_io(cell, script)
    bare = replace(cell, stations=())
    assert load_cell_io(bare, script).signal("press_busy") == ("DI", 100)
    for bad, message in (('"DI[0]"', "DI\\[0\\]: I/O numbers start at 1"), ('"DI[101]=ON"', "is not a signal like"),
                         ("101", "101 is not a signal like")):
        script.write_text(f"[signals]\nmould_closed = {bad}\n", encoding="utf-8")
        with pytest.raises(InputError, match=f"io.toml: signals.mould_closed: .*{message}"):
            load_cell_io(bare, script)
    script.write_text("[signals]\n", encoding="utf-8")
    with pytest.raises(InputError, match="signals.mould_closed: missing .* the closed signal of a press station"):
        load_cell_io(bare, script).signal("mould_closed")
