"""TP programs: every statement form, the corpus (parse or documented rejection, round trip), the checker,
the virtual controller, errors with positions, and a fuzzed parser."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armtwin import load_robot
from armtwin.cell import load_cell
from armtwin.errors import ParseError
from armtwin.tp import parse_file, parse_instruction, parse_text
from armtwin.tp.check import Frames, check
from armtwin.tp.interpreter import Deadlock, IOScript, VirtualController
from armtwin.cell.cell_io import load_cell_io
from armtwin.cell.programs import builtin_program_path, cell_frames, default_io_path
from armtwin.tp.write import write

from conftest import shared_path

#: Corpus files that must be refused, and why (see shared/corpus/tp/INDEX.md).
REJECTED = {
    "onerobotics__go-fanuc/testdata__md__errall.LS": "not a TP program",  # an alarm log with .ls extension
    "JuniorNatalin__VASC/KJLTVX__Backups__15.07.2024__LTVL__kjltvl411630r01__german__up003.LS":
        "unsupported listing language",
    "JuniorNatalin__VASC/KJLTVX__Descarregar__LTVL__1120R01__FOLGE020.LS": "unsupported listing language",
}
#: Controller exports the writer reproduces byte for byte.
IDENTICAL = ["dlozina__fanuc_robot_template/chk_home.LS", "svecster__bp/init.LS",
             "JuniorNatalin__VASC/BVTU__Descarregar__1050R01__UP021.LS",
             "GilbertPan97__SnapMaster/datas__LeiChi-12.22__cam0__calib_0.LS"]

FORMS = [
    ("J P[1:foo] 100% FINE", "motion"), ("L PR[R[1]] 100mm/sec CNT100", "motion"),
    ("J P[1] R[1]% CNT R[1]", "motion"), ("L P[1] 10000cm/min FINE", "motion"), ("L P[1] max_speed FINE", "motion"),
    ("J P[1] 600msec FINE", "motion"), ("L P[1] 100mm/sec FINE ACC100 Offset,PR[1:foo] Tool_Offset", "motion"),
    ("L P[1] 100mm/sec FINE Skip,LBL[1],PR[1]=LPOS", "motion"), ("L P[1] 100mm/sec FINE TB .1sec,CALL SR[1]", "motion"),
    ("L P[1] 100mm/sec FINE TB 1.0sec,DO[1]=PULSE,1.0sec", "motion"), ("L P[1] 100mm/sec FINE DB 1.0mm,CALL FOO", "motion"),
    ("L P[1] 100mm/sec FINE AP_LDR[1]", "motion"), ("L P[1] 100mm/sec CD25 RTCP", "motion"),
    ("C P[2] P[3] 100mm/sec FINE", "motion_via"), ("R[1]=(-3.14)", "assignment"), ("R[1]=R[2]+1*R[3] MOD 2", "assignment"),
    ("PR[1,1:foo]=5", "assignment"), ("PR[1]=LPOS", "assignment"), ("$foo[1].$bar=R[1]", "assignment"),
    ("SR[1]=SUBSTR SR[2],1,10", "string_assignment"), ("DO[1:foo]=ON", "io_set"), ("DO[1]=PULSE,0.1sec", "io_set"),
    ("F[1]=((F[2] AND F[3]) OR (F[4] AND F[5]))", "io_set"), ("GO[1]=R[3]", "io_set"),
    ("IF R[1]<>1,JMP LBL[1]", "if_stmt"), ("IF (!F[1]),CALL FOO(1)", "if_stmt"), ("IF (ON),R[1]=(1)", "if_stmt"),
    ("IF (DI[1]=ON AND R[2]>3) THEN", "if_then"), ("ELSE", "else_stmt"), ("ENDIF", "endif_stmt"),
    ("SELECT R[1]=1,JMP LBL[1]", "select_stmt"), ("=(-1),CALL FOO", "select_case"), ("ELSE,JMP LBL[2]", "select_else"),
    ("FOR R[1]=10 DOWNTO 1", "for_stmt"), ("ENDFOR", "endfor_stmt"), ("WAIT 5.00(sec)", "wait_time"),
    ("WAIT R[1]=1 AND DI[2]=ON TIMEOUT,LBL[1]", "wait_condition"), ("WAIT (DI[1])", "wait_condition"),
    ("JMP LBL[R[1]]", "jump"), ("LBL[2:two]", "label"), ("CALL FOO(1,'bar',R[1],AR[1])", "call"),
    ("RUN FOO", "run"), ("END", "end_stmt"), ("ABORT", "abort_stmt"), ("PAUSE", "pause_stmt"),
    ("UFRAME_NUM=R[1]", "frame_select"), ("UTOOL[1]=PR[1]", "frame_set"), ("PAYLOAD[R[1]]", "payload"),
    ("OVERRIDE=5%", "override"), ("TIMER[1]=START", "timer"), ("MESSAGE[ENTER RECIPE IN R[10]]", "message"),
    ("SKIP CONDITION DI[1]=ON", "condition_stmt"), ("LOCK PREG", "lock_stmt"), ("MONITOR END FOO", "monitor"),
    ("UALM[1]", "ualm"), ("RSR[1]=ENABLE", "rsr"), ("ERROR_PROG=SR[R[1]]", "prog_setting"),
    ("TC_ONLINE (DI[1] AND (F[2] OR F[3]))", "generic"), ("SET_STEP(11)", "generic"),
    ("Arc Start[1]", "generic"), ("!remark text", "remark"), ("//J P[1] 100% FINE", "commented"), ("", "blank"),
]


@pytest.mark.parametrize("text, kind", FORMS)
def test_every_statement_form(text, kind):
    ins = parse_instruction(text)
    assert ins.kind == kind
    if ins.tree is not None:
        assert parse_instruction(ins.text).text == ins.text  # canonical text is a fixed point


def _corpus():
    root = shared_path("corpus", "tp")
    return root, sorted(root.glob("*/*.LS"))


def test_corpus_parses_or_is_rejected_for_its_reason():
    root, files = _corpus()
    assert len(files) == 71
    for path in files:
        key = str(path.relative_to(root))
        if key in REJECTED:
            with pytest.raises(ParseError, match=REJECTED[key]):
                parse_file(path)
        else:
            parse_file(path)


def test_corpus_round_trips_and_controller_exports_are_reproduced():
    root, files = _corpus()
    identical = 0
    for path in files:
        if str(path.relative_to(root)) in REJECTED:
            continue
        program = parse_file(path)
        text = write(program)
        again = parse_text(text, str(path))
        assert (again.instructions, again.positions, again.appl) == (program.instructions, program.positions,
                                                                     program.appl), path
        assert write(again) == text, path  # fmt is a fixed point (LINE_COUNT is recounted once)
        identical += text == path.read_bytes().decode("latin-1")
    assert identical >= 60
    for name in IDENTICAL:
        path = root / name
        assert write(parse_file(path)) == path.read_bytes().decode("latin-1"), name


def test_errors_give_file_line_col_and_the_text(tmp_path):
    path = tmp_path / "BAD.LS"
    path.write_text("/PROG BAD\n/MN\n   1:  R[1]=) ;\n/POS\n/END\n")
    with pytest.raises(ParseError) as err:
        parse_file(path)
    assert str(err.value).startswith(f"{path}:3:") and "R[1]=)" in str(err.value)
    with pytest.raises(ParseError, match="not closed with ';'"):
        parse_text("/PROG A\n/MN\n   1:  R[1]=1\n/END\n")


PROGRAM = textwrap.dedent("""\
    /PROG  CHECKME
    /ATTR
    LINE_COUNT	= 3;
    /MN
       1:  LBL[1] ;
       2:J P[1] 150% FINE    ;
       3:L P[2] 3000mm/sec CNT120    ;
       4:L P[3] 50% FINE    ;
       5:  JMP LBL[9] ;
       6:  IF R[1]=1 THEN ;
       7:J P[4] 50% FINE    ;
       8:J P[5] 50% FINE    ;
    /POS
    P[1]{
       GP1:
    	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
    	X =  1800.000  mm,	Y =     0.000  mm,	Z =   400.000  mm,
    	W =   180.000 deg,	P =     0.000 deg,	R =   180.000 deg
    };
    P[2]{
       GP1:
    	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
    	X =  4800.000  mm,	Y =     0.000  mm,	Z =   400.000  mm,
    	W =   180.000 deg,	P =     0.000 deg,	R =   180.000 deg
    };
    P[3]{
       GP1:
    	UF : F, UT : F,		CONFIG : 'N U T, 0, 0, 0',
    	X = ********  mm,	Y = ********  mm,	Z = ********  mm,
    	W = ******** deg,	P = ******** deg,	R = ******** deg
    };
    P[5]{
       GP1:
    	UF : 0, UT : 1,
    	J1=   200.000 deg,	J2=     0.000 deg,	J3=     0.000 deg,
    	J4=     0.000 deg,	J5=     0.000 deg,	J6=     0.000 deg
    };
    /END
    """)


def test_checker_finds_what_a_controller_would_refuse(ic):
    program = parse_text(PROGRAM, "CHECKME.LS")
    frames = Frames({0: np.eye(4)}, {0: None, 1: ic.tool("gripper")})
    found = {(d.line, d.code) for d in check(program, ic, frames)}
    assert (6, "speed-limit") in found and (7, "speed-limit") in found and (7, "termination") in found
    assert (8, "speed-unit") in found and (8, "uninitialised-position") in found
    assert (9, "undefined-label") in found and (10, "block-structure") in found
    assert (11, "missing-position") in found and (1, "line-count") in found
    assert any(code == "unreachable" for _, code in found)
    assert any(code == "joint-limit" for _, code in found)  # P[5]: J1 = 200 deg
    assert all(d.severity == "warning" for d in check(program, ic, frames) if d.code == "line-count")


def test_the_thesis_program_checks_clean_and_runs_one_cycle():
    cell = load_cell()
    robot = load_robot(cell.robot)
    program = parse_file(builtin_program_path())
    assert check(program, robot, cell_frames(cell, robot)) == []
    vc = VirtualController(program, robot, cell_frames(cell, robot), load_cell_io(cell, default_io_path()).io_script())
    trace = vc.run(cycles=1)
    starts = [e.start for e in trace]
    assert starts == sorted(starts)
    assert 50.0 < vc.time < 70.0  # the press forms for 50 s; motion at FANUC J 80 % / L 1500 mm/sec
    assert trace[-1].text == "JMP LBL[1]"
    assert vc.io["DO", 1] == 0.0 and vc.io["DO", 107] == 1.0


def _controller(tmp_path, body: str, io: IOScript = IOScript(), **kwargs):
    (tmp_path / "MAIN.LS").write_text(f"/PROG  MAIN\n/MN\n{body}\n/POS\n/END\n")
    (tmp_path / "SUB.LS").write_text("/PROG  SUB\n/MN\n   1:  R[9]=R[9]+1 ;\n   2:  END ;\n/POS\n/END\n")
    program = parse_file(tmp_path / "MAIN.LS")
    robot = load_robot()
    return VirtualController(program, robot, Frames({0: np.eye(4)}, {1: None}), io, folder=tmp_path,
                             J_start=np.zeros(6), **kwargs)


def test_interpreter_branches_loops_calls_and_waits(tmp_path):
    body = "\n".join(f"{n:>4}:  {line} ;" for n, line in enumerate([
        "R[1]=0", "FOR R[2]=1 TO 5", "R[1]=R[1]+R[2]", "ENDFOR", "IF R[1]=15 THEN", "R[3]=1", "ELSE", "R[3]=2",
        "ENDIF", "SELECT R[3]=1,CALL SUB", "=2,JMP LBL[5]", "CALL SUB", "DO[1]=PULSE,0.5sec", "WAIT DI[4]=ON",
        "WAIT 1.50(sec)", "LBL[5]", "END"], start=1))
    io = IOScript({}, (__import__("armtwin.tp.interpreter", fromlist=["IORule"]).IORule(("DO", 1, 1.0), ("DI", 4, 1.0), 2.0),))
    vc = _controller(tmp_path, body, io)
    vc.run(cycles=None)
    assert vc.R[1] == 15 and vc.R[3] == 1 and vc.R[9] == 2
    assert vc.time == pytest.approx(3.5)  # the DI comes 2 s after the pulse, then 1.5 s of WAIT
    assert vc.io["DO", 1] == 0.0  # the pulse ended


def test_wait_timeout_jumps_and_a_missing_signal_deadlocks(tmp_path):
    vc = _controller(tmp_path, "   1:  $WAITTMOUT=500 ;\n   2:  WAIT DI[7]=ON TIMEOUT,LBL[2] ;\n   3:  R[1]=1 ;\n"
                     "   4:  LBL[2] ;\n   5:  END ;", wait_timeout=60.0)
    vc.run(cycles=None)
    assert vc.time == pytest.approx(5.0) and 1 not in vc.R
    stuck = _controller(tmp_path, "   1:  WAIT DI[7]=ON ;\n   2:  END ;", wait_timeout=5.0)
    with pytest.raises(Deadlock, match=r"DI\[7\] is OFF; no I/O rule sets it"):
        stuck.run(cycles=None)


def test_breakpoints_and_stepping(tmp_path):
    vc = _controller(tmp_path, "   1:  R[1]=1 ;\n   2:  R[1]=2 ;\n   3:  R[1]=3 ;\n   4:  END ;")
    line_two = vc.stack[0].program.instructions[1].line
    vc.breakpoints = {line_two}
    vc.run(cycles=None)
    assert vc.R[1] == 1
    vc.step()
    assert vc.R[1] == 2


def test_override_slows_motion(tmp_path):
    body = "   1:  OVERRIDE={} ;\n   2:J P[1] 100% FINE    ;\n   3:  END ;"
    pos = ("P[1]{\n   GP1:\n\tUF : 0, UT : 1,\t\n\tJ1=    60.000 deg,\tJ2=     0.000 deg,\tJ3=     0.000 deg,\n"
           "\tJ4=     0.000 deg,\tJ5=   -90.000 deg,\tJ6=     0.000 deg\n};")
    times, peaks = [], []
    for override in (100, 50):
        (tmp_path / "MOVE.LS").write_text(f"/PROG  MOVE\n/MN\n{body.format(str(override) + '%')}\n/POS\n{pos}\n/END\n")
        vc = VirtualController(parse_file(tmp_path / "MOVE.LS"), load_robot(), Frames({0: np.eye(4)}, {1: None}),
                               J_start=np.radians([0, 0, 0, 0, -90, 0]))
        vc.run(cycles=None)
        times.append(vc.time)
        peaks.append(max(np.abs(traj.J_dot).max() for _, traj in vc.motions))
    assert times[1] > 1.25 * times[0]
    assert peaks[1] <= 0.5 * peaks[0] + 1e-9  # OVERRIDE=50% halves the J speed


@settings(max_examples=300, deadline=None)
@given(st.lists(st.text(alphabet="JLPRDOI[]():=,;!%. 0123456789ABCFENTmsec/-+*'\"$_", max_size=40), max_size=6))
def test_fuzzed_programs_fail_only_with_parse_errors(lines):
    text = "/PROG  FUZZ\n/MN\n" + "\n".join(f"{k + 1:>4}:  {line}" for k, line in enumerate(lines)) + "\n/POS\n/END\n"
    try:
        program = parse_text(text)
    except ParseError:
        return
    assert parse_text(write(program)) == program


def test_cli_check_json_and_exit_codes(tmp_path):
    bad = tmp_path / "CHECKME.LS"
    bad.write_text(PROGRAM)
    run = subprocess.run([sys.executable, "-m", "armtwin", "tp", "check", "--json", str(bad)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 1
    report = json.loads(run.stdout)
    assert report["ok"] is False
    assert set(report["diagnostics"][0]) >= {"line", "col", "severity", "code", "message"}
    good = subprocess.run([sys.executable, "-m", "armtwin", "tp", "check", str(builtin_program_path())],
                          capture_output=True, text=True, timeout=120)
    assert good.returncode == 0 and "0 error(s)" in good.stdout


def test_checker_and_controller_never_crash_on_real_programs(ic):
    """Programs written for other cells: every outcome is a result or an armtwin error, never a traceback."""
    from armtwin.errors import ArmtwinError

    root, files = _corpus()
    frames = Frames({i: np.eye(4) for i in range(10)}, {i: ic.tool("gripper") for i in range(10)})
    outcomes = {"ran": 0, "refused": 0}
    for path in files:
        if str(path.relative_to(root)) in REJECTED:
            continue
        program = parse_file(path)
        check(program, ic, frames)
        try:
            VirtualController(program, ic, frames, wait_timeout=2.0, J_start=np.radians([0, 0, 0, 0, -90, 0])).run(
                cycles=1, max_time=300.0)
            outcomes["ran"] += 1
        except ArmtwinError:
            outcomes["refused"] += 1
    assert outcomes["ran"] >= 5 and outcomes["ran"] + outcomes["refused"] == len(files) - len(REJECTED)


def test_a_loop_that_never_lets_time_pass_is_reported(tmp_path):
    from armtwin.tp.interpreter import ProgramFault

    vc = _controller(tmp_path, "   1:  LBL[1] ;\n   2:  $SPIN=$SPIN+1 ;\n   3:  JMP LBL[1] ;")
    with pytest.raises(ProgramFault, match="without simulated time passing"):
        vc.run(cycles=None)
    assert vc.sysvars["$SPIN"] > 30_000
