"""The rest of the TP language (one test per statement form) and a virtual controller that runs each line
faithfully or stops naming it: time-based speeds, INC, frames, register ranges, options it cannot honour."""

import numpy as np
import pytest

from armtwin import load_robot
from armtwin.conventions import pose_to_xyzwpr
from armtwin.kinematics import config_of, fk
from armtwin.tp import instructions as ti
from armtwin.tp import parse_file, parse_instruction, parse_text
from armtwin.tp.check import Frames, check
from armtwin.tp.interpreter import ProgramFault, VirtualController
from armtwin.tp.write import write

FORMS = [
    ("SET SEGMENT(52)", "generic", ti.Application), ("Program Status(5)", "generic", ti.Application),
    ("LATCH TOOL", "generic", ti.Application), ("Weld Start[1,20]", "generic", ti.Application),
    ("Weld End[5,7]", "generic", ti.Application), ("L P[2] 100mm/sec FINE Weld Start[1,20]", "motion", ti.Motion),
    ("L P[4] WELD_SPEED FINE Weld End[5,7] DB 3.0mm,GO[3:ch]=1", "motion", ti.Motion),
    ("Weave Sine[1]", "generic", ti.Application), ("Weave Circle[0.8Hz,4.0mm,0.0s,0.0s]", "generic", ti.Application),
    ("Weave End", "generic", ti.Application), ("Track TAST[1]", "generic", ti.Application),
    ("Track End", "generic", ti.Application), ("Search Start [1] PR[32]", "generic", ti.Application),
    ("J P[9] 5% CNT50 Search[-Z]", "motion", ti.Motion), ("Search End", "generic", ti.Application),
    ("Touch Offset PR[32]", "generic", ti.Application), ("Touch Offset End", "generic", ti.Application),
    ("PALLETIZING-B_1", "pallet", ti.Application), ("J PAL_1[A_1] 70% CNT50", "motion", ti.Motion),
    ("L PAL_1[BTM] 100mm/sec FINE", "motion", ti.Motion), ("L PAL_1[R_1] 300mm/sec CNT50", "motion", ti.Motion),
    ("PALLETIZING-END_1", "pallet", ti.Application), ("CALL -INST_PAYLOAD(2,0,2,.5)", "call", ti.Call),
    ("VISION RUN_FIND 'X'", "vision", ti.Vision), ("VISION GET_OFFSET 'X' VR[1] JMP LBL[990]", "vision", ti.Vision),
    ("VISION GET_NFOUND 'X' R[1]", "vision", ti.Vision), ("PR[28]=VR[1].FOUND_POS[1]", "assignment", ti.Assign),
    ("PR[31]=VR[1].OFFSET", "assignment", ti.Assign), ("R[3]=VR[1].MODELID", "assignment", ti.Assign),
    ("IF ERR_NUM=0,JMP LBL[1]", "if_stmt", ti.If), ("WAIT RI[7]=ON+", "wait_condition", ti.WaitCondition),
    ("IF DI[1]=OFF-,JMP LBL[2]", "if_stmt", ti.If), ("$WAITTMOUT=500", "assignment", ti.Assign),
    ("R[1]=STR_LEN SR[1]", "string_assignment", ti.StringAssign),
    ("SR[2]=SUBSTR SR[1],R[1],R[2]", "string_assignment", ti.StringAssign),
    ("MONITOR WRK_FALL", "monitor", ti.Setting), ("MONITOR END WRK_FALL", "monitor", ti.Setting),
    ("COL GUARD ADJUST", "generic", ti.Application), ("L P[1] 100mm/sec FINE RT_LD50", "motion", ti.Motion),
    ("L P[1] 100mm/sec FINE AP_LD20", "motion", ti.Motion), ("L P[1] max_speed FINE", "motion", ti.Motion),
    ("J P[1] 100% FINE Wjnt", "motion", ti.Motion), ("LOCK PREG", "lock_stmt", ti.Setting),
    ("UALM[3]", "ualm", ti.Setting), ("Open hand 1", "generic", ti.Application),
]


@pytest.mark.parametrize("text, kind, typed", FORMS)
def test_every_new_statement_form(text, kind, typed):
    ins = parse_instruction(text)
    assert ins.kind == kind and isinstance(ins.op, typed)
    assert parse_instruction(ins.text).text == ins.text


def test_typed_values_of_the_new_forms():
    m = parse_instruction("L P[4] WELD_SPEED FINE Weld End[5,7] DB 3.0mm,GO[3:ch]=1").op
    assert [o.name for o in m.options] == ["Weld End", "DB"] and m.options[0].refs == (ti.Number(5.0), ti.Number(7.0))
    assert isinstance(m.options[1].action, ti.IOSet) and m.speed.quantity == "weld"
    assert parse_instruction("J P[1] 2000msec FINE").op.speed.si(2000.0) == pytest.approx(2.0)
    assert parse_instruction("L P[1] 600cm/min FINE").op.speed.si(600.0) == pytest.approx(0.1)
    edge = parse_instruction("WAIT RI[7]=ON+").op.condition
    assert edge == ti.Compare("=", ti.Ref("RI", ti.Number(7.0)), ti.Edge(True))
    assert parse_instruction("Weave Circle[0.8Hz,4.0mm,0.0s,0.0s]").op.args[0] == ti.Number(0.8)
    assert parse_instruction("Open hand 1").op.known is False


def _program(body: list[str], positions: str = "", extra: str = "") -> str:
    mn = "\n".join(f"{n:>4}:{'' if line[:2] in ('J ', 'L ') else '  '}{line} ;" for n, line in enumerate(body, 1))
    return f"/PROG  T\n/ATTR\n{extra}/MN\n{mn}\n/POS\n{positions}/END\n"


def _joint_record(n: int, J_deg, ut: int = 1) -> str:
    a = [f"J{i + 1}={v:>10.3f} deg" for i, v in enumerate(J_deg)]
    return (f"P[{n}]{{\n   GP1:\n\tUF : 0, UT : {ut},\n\t{a[0]},\t{a[1]},\t{a[2]},\n\t{a[3]},\t{a[4]},\t{a[5]}\n}};\n")


def _cart_record(n: int, xyzwpr, config: str, uf: int = 0, ut: int = 1) -> str:
    x = [f"{k} ={v:>10.3f} {'mm' if k in 'XYZ' else 'deg'}" for k, v in zip("XYZWPR", xyzwpr)]
    return (f"P[{n}]{{\n   GP1:\n\tUF : {uf}, UT : {ut},\t\tCONFIG : '{config}',\n\t{x[0]},\t{x[1]},\t{x[2]},\n"
            f"\t{x[3]},\t{x[4]},\t{x[5]}\n}};\n")


HOME = [0.0, 0.0, 0.0, 0.0, -90.0, 0.0]


def _vc(tmp_path, text: str, **kwargs):
    path = tmp_path / "T.LS"
    path.write_text(text)
    robot = load_robot()
    return VirtualController(parse_file(path), robot, Frames({0: np.eye(4)}, {0: None, 1: None}), folder=tmp_path,
                             J_start=np.radians(HOME), **kwargs)


def test_time_based_speeds_take_their_time(tmp_path):
    robot = load_robot()
    goal = np.radians([30.0, 10.0, -5.0, 0.0, -80.0, 20.0])
    xyzwpr = pose_to_xyzwpr(fk(robot, goal))
    text = _program(["J P[1] 2000msec FINE", "L P[2] 2sec FINE"],
                    _joint_record(1, np.degrees(goal)) + _cart_record(2, xyzwpr + np.array([0, 0, -200, 0, 0, 0]),
                                                                      str(config_of(robot.geometry, goal))))
    vc = _vc(tmp_path, text)
    vc.run(cycles=None)
    durations = [traj.duration for _, traj in vc.motions]
    assert durations == pytest.approx([2.0, 2.0], abs=0.01)


def test_inc_is_an_increment_and_frames_are_checked(tmp_path):
    text = _program(["J P[1] 50% FINE INC"], _joint_record(1, [10, 0, 0, 0, 0, 0]))
    vc = _vc(tmp_path, text)
    vc.run(cycles=None)
    assert np.degrees(vc.J) == pytest.approx(np.array(HOME) + [10, 0, 0, 0, 0, 0], abs=1e-6)
    for body, message in ((["UTOOL_NUM=5"], "UTOOL 5 is not defined"), (["R[0]=1"], r"R\[0\]: index 0 is out of range"),
                          (["R[201]=1"], "this controller has 200 R"), (["JMP LBL[...]"], "unfinished line"),
                          (["Open hand 1"], "does not know"), (["RUN OTHER"], "RUN OTHER starts a task"),
                          (["CALL -MISSING"], "CALL -MISSING: no -MISSING.LS")):
        with pytest.raises(ProgramFault, match=message) as err:
            _vc(tmp_path, _program(body)).run(cycles=None)
        assert "T.LS:4: line 1" in str(err.value)


def test_options_the_run_cannot_honour_stop_it_naming_the_line(tmp_path):
    text = _program(["R[1]=1", "J P[1] 50% FINE Skip,LBL[1]"], _joint_record(1, [10, 0, 0, 0, -90, 0]))
    with pytest.raises(ProgramFault, match=r"line 2 .*Skip,LBL\[1\].*not run by the virtual controller"):
        _vc(tmp_path, text).run(cycles=None)
    grouped = _program(["R[1]=1"], extra="DEFAULT_GROUP\t= *,1,*,*,*;\n")
    with pytest.raises(ProgramFault, match="motion group"):
        _vc(tmp_path, grouped)


def test_uframe_set_by_the_program_moves_the_target(tmp_path):
    robot = load_robot()
    goal = np.radians([20.0, 5.0, 0.0, 0.0, -90.0, 0.0])
    world = pose_to_xyzwpr(fk(robot, goal))
    shift = np.array([100.0, -50.0, 30.0, 0.0, 0.0, 0.0])
    text = _program(["PR[1]=LPOS", "PR[1,1]=100", "PR[1,2]=(-50)", "PR[1,3]=30", "PR[1,4]=0", "PR[1,5]=0",
                     "PR[1,6]=0", "UFRAME[2]=PR[1]", "UFRAME_NUM=2", "L P[1] 500mm/sec FINE"],
                    _cart_record(1, world - shift, str(config_of(robot.geometry, goal)), uf=2))
    vc = _vc(tmp_path, text)
    vc.run(cycles=None)
    assert pose_to_xyzwpr(fk(robot, vc.J)) == pytest.approx(world, abs=1e-3)


def test_checker_reports_unfinished_and_unknown_lines_and_skips_inc_and_touch_up(tmp_path):
    text = _program(["UTOOL_NUM=Constant", "Open hand 1", "J P[1] 50% FINE INC", "END", "J P[2] 50% FINE"],
                    _joint_record(1, [500, 0, 0, 0, 0, 0]) + _joint_record(2, [500, 0, 0, 0, 0, 0]))
    found = {(d.line, d.code, d.severity) for d in check(parse_text(text), load_robot(),
                                                        Frames({0: np.eye(4)}, {1: None}))}
    assert (4, "unfinished-line", "error") in found and (5, "unknown-instruction", "warning") in found
    assert not any(code == "joint-limit" for _, code, _ in found)  # INC and touch-up positions are not judged
    assert write(parse_text(text)).count("UTOOL_NUM=Constant") == 1


def test_export_runs_as_planned_or_says_why_and_keeps_the_charge_limit():
    from armtwin.cell import load_cell
    from armtwin.cell.programs import cell_frames
    from armtwin.cell.transfer import plan_hot_transfer
    from armtwin.tp.export import trajectory_program

    cell = load_cell()
    plan = plan_hot_transfer(cell)
    robot = load_robot(cell.robot)
    limit = plan.summary.payload_accel_limit_m_s2
    exported = trajectory_program("TRANSFER", robot, robot.tool(cell.tool), plan.optimal, 0.3, plan.dyn, limit)
    assert exported.peak_payload_accel <= limit * 1.001
    assert abs(exported.run_s / exported.planned_s - 1.0) <= 0.05 or "FANUC" in exported.limited_by
    assert exported.run_s < 1.25 * exported.planned_s
    # the program built in memory checks and runs like its parsed text
    parsed = parse_text(write(exported.program))
    frames = Frames({0: np.eye(4)}, {0: None, 1: robot.tool(cell.tool)}, uframe=0, utool=1)
    assert [d for d in check(exported.program, robot, frames) if d.severity == "error"] == []
    times = []
    for program in (exported.program, parsed):
        vc = VirtualController(program, robot, frames, J_start=plan.optimal.J[0])
        vc.run(cycles=None)
        times.append(vc.time)
    assert times[0] == pytest.approx(times[1], abs=2e-3) and times[0] == pytest.approx(exported.run_s, abs=2e-3)
    assert cell_frames(cell, robot).uframe == 1  # the thesis cell's programs start in its UF 1


def test_cli_says_which_robot_and_cell_stops_at_listing_lines_and_caps_time(tmp_path):
    from typer.testing import CliRunner

    from armtwin.cli.main import app

    loop = tmp_path / "LOOP.LS"
    loop.write_text(_program(["LBL[1]", "R[1]=R[1]+1", "WAIT 1.00(sec)", "JMP LBL[1]"]))
    runner = CliRunner()
    checked = runner.invoke(app, ["tp", "check", str(loop)])
    assert checked.exit_code == 0 and checked.stdout.splitlines()[0].startswith("judged with robot r2000ic_210f, cell")
    assert "assumed" in checked.stdout.splitlines()[0]
    robot_only = runner.invoke(app, ["tp", "check", str(loop), "--robot", "r2000ic_210f"])
    assert "no cell" in robot_only.stdout.splitlines()[0]
    stopped = runner.invoke(app, ["tp", "run", str(loop), "--break", "3", "--cycles", "5"])
    assert stopped.exit_code == 0 and "stopped before line 3 (WAIT 1.00(sec))" in stopped.stdout
    assert "R[1]=1" in stopped.stdout and "LPOS in UF 1, UT 1" in stopped.stdout
    missing = runner.invoke(app, ["tp", "run", str(loop), "--break", "9"])
    assert missing.exit_code == 2 and "has no line 9" in missing.stderr
    capped = runner.invoke(app, ["tp", "run", str(loop), "--max-time", "3", "--cycles", "10"])
    assert capped.exit_code == 1 and "simulated-time cap of 3 s" in capped.stderr


def test_offset_tb_actions_edges_and_timers_run_as_documented(tmp_path):
    from armtwin.tp.io_script import IORule, IOScript

    robot = load_robot()
    goal = np.radians([20.0, 5.0, 0.0, 0.0, -90.0, 0.0])
    world = pose_to_xyzwpr(fk(robot, goal))
    text = _program(["UFRAME_NUM=0", "PR[2]=LPOS", "PR[2]=PR[2]-PR[2]", "PR[2,3]=(-40)", "TIMER[1]=RESET",
                     "TIMER[1]=START", "L P[1] 500mm/sec FINE Offset,PR[2] TB 0.20sec,DO[5]=ON", "TIMER[1]=STOP",
                     "DO[6]=ON", "WAIT DI[6]=ON+", "R[1]=TIMER[1]"],
                    _cart_record(1, world, str(config_of(robot.geometry, goal))))
    path = tmp_path / "T.LS"
    path.write_text(text)
    io = IOScript({}, (IORule(("DO", 6, 1.0), ("DI", 6, 1.0), 0.5),))
    vc = VirtualController(parse_file(path), robot, Frames({0: np.eye(4)}, {0: None, 1: None}), io,
                           J_start=np.radians(HOME))
    vc.run(cycles=None)
    reached = pose_to_xyzwpr(fk(robot, vc.J))
    assert reached == pytest.approx(world + np.array([0, 0, -40, 0, 0, 0]), abs=1e-3)  # Offset,PR[2] in the UF
    move = next(e for e in vc.trace if e.kind == "motion" and "Offset" in e.text)
    assert vc.io["DO", 5] == 1.0 and vc.regs.changed["DO", 5] == pytest.approx(move.end - 0.2, abs=2e-3)
    assert vc.time == pytest.approx(move.end + 0.5, abs=1e-6)  # the WAIT saw DI[6] rise 0.5 s after DO[6]
    assert vc.R[1] == pytest.approx(move.end - move.start, abs=1e-6)  # TIMER[1] timed the move


def test_a_for_loop_whose_range_is_empty_skips_its_body_and_timeout_defaults_to_30_s(tmp_path):
    vc = _vc(tmp_path, _program(["R[2]=0", "FOR R[1]=5 TO 1", "R[2]=R[2]+1", "ENDFOR", "R[3]=7"]))
    vc.run(cycles=None)
    assert vc.R[2] == 0 and vc.R[3] == 7
    vc = _vc(tmp_path, _program(["WAIT DI[1]=ON TIMEOUT,LBL[1]", "R[1]=1", "LBL[1]"]))
    vc.run(cycles=None)
    assert vc.time == pytest.approx(30.0) and 1 not in vc.R  # $WAITTMOUT = 3000 (1/100 s) as shipped


def test_cli_exits_1_when_the_controller_stops_the_program(tmp_path):
    from typer.testing import CliRunner

    from armtwin.cli.main import app

    path = tmp_path / "ALARM.LS"
    path.write_text(_program(["R[0]=1"]))
    result = CliRunner().invoke(app, ["tp", "run", str(path)])
    assert result.exit_code == 1 and "ALARM.LS:4: line 1 'R[0]=1'" in result.stderr


def test_a_palletizing_program_with_its_appl_block_parses_and_round_trips():
    text = ("/PROG  STACK\r\n/ATTR\r\nDEFAULT_GROUP\t= 1,*,*,*,*;\r\n/APPL\r\nPalletizing[1];\r\n\tCONFIG:\r\n"
            "\t\tPALLETIZING-B_1 \"\" ;\r\n\t\tTYPE = \tPALLET ;\r\n\t\tROWS    = \t[2] ;\r\n\tBOTTOM:\r\n"
            "\t\tP [1,1,1]{\r\n\t\t     GP1:\r\n\t\t\t UF : 0, UT : 1,    CONFIG : 'N U T, 0, 0, 0',\r\n"
            "\t\t\t X =  400.000  mm,  Y = -100.000  mm,  Z = -300.000  mm,\r\n"
            "\t\t\t W = -180.000 deg,  P =     .000 deg,  R =   10.000 deg\r\n\t\t};\r\n/MN\r\n"
            "   1:  PALLETIZING-B_1 ;\r\n   2:J PAL_1[A_1] 70% CNT50    ;\r\n   3:L PAL_1[BTM] 100mm/sec FINE    ;\r\n"
            "   4:L PAL_1[R_1] 300mm/sec CNT50    ;\r\n   5:  PALLETIZING-END_1 ;\r\n/POS\r\n/END\r\n")
    program = parse_text(text)
    assert [i.kind for i in program.instructions] == ["pallet", "motion", "motion", "motion", "pallet"]
    assert program.instructions[1].op.targets[0] == ti.Ref("PAL_1", ti.Text("A_1"))
    assert "P [1,1,1]{" in "\n".join(program.appl) and write(program) == text


def test_tp_export_reproduces_the_plan_within_5_percent_keeping_the_charge_limit(tmp_path):
    """`tp export` then `tp run` on its file, as a user would: the run takes the planned time within 5 % (its JSON
    says by how much, and which FANUC semantics shape it), and the charge's acceleration, recomputed from the
    run's TCP positions by finite differences (not by the dynamics' classical acceleration), keeps the limit."""
    import json

    from typer.testing import CliRunner

    from armtwin.cell.programs import resolve, run_program
    from armtwin.cli.main import app

    path = tmp_path / "TRANSFER.LS"
    result = CliRunner().invoke(app, ["tp", "export", "-o", str(path), "--json"])
    assert result.exit_code == 0, result.output
    figures = json.loads(result.stdout)
    assert figures["keeps_limit"] and figures["peak_payload_accel_m_s2"] <= 5.0 * 1.001
    assert figures["within_5_percent"] and 0.0 < figures["gap_percent"] <= 5.0 and figures["limited_by"] is None
    assert any("0.3 s" in s and "LinearSpeed.accel_time" in s for s in figures["semantics"])
    run = run_program(path, resolve())  # the thesis cell: its geometry judges the run
    assert run.cycle_time_s == pytest.approx(figures["run_s"], abs=2e-3)
    assert run.cycle_time_s <= 1.05 * figures["planned_s"] and run.summary.verdicts == ()
    robot = load_robot()
    p = fk(robot, run.reference.J, robot.tool("gripper"))[:, :3, 3]
    accel = np.linalg.norm(np.diff(p, 2, axis=0), axis=1) / run.reference.dt ** 2
    assert accel.max() <= 5.0 * 1.01
    assert CliRunner().invoke(app, ["tp", "export", "--json"]).exit_code == 2  # --json needs -o for the program
