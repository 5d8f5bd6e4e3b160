"""The parser reads every corpus program as the grammar alone reads it (fast paths off, every instruction and
/POS record parsed by lark), down to the typed instructions, and its errors name the file, line and column."""

from dataclasses import fields
from pathlib import Path

import pytest

import armtwin.tp.parse as P
from armtwin.errors import ParseError
from armtwin.tp import instructions
from armtwin.tp.ast import Instruction

from conftest import shared_path


def corpus() -> list[Path]:
    """The corpus's programs (the test skips without the reference data)."""
    return sorted(shared_path("corpus", "tp").glob("*/*.LS"))


def _everything(ins: Instruction) -> tuple:
    """Every field of an instruction, also those equality leaves out (line, column, number, spacing)."""
    return tuple(getattr(ins, f.name) for f in fields(Instruction) if f.name not in ("build", "typed"))


def _parse_all() -> dict:
    out = {}
    for path in corpus():
        try:
            out[path] = P.parse_file(path)
        except ParseError as exc:
            out[path] = str(exc)
    return out


@pytest.fixture(scope="module")
def both():
    """(the programs as armtwin reads them, as the grammar alone reads them), every cache cleared before each."""
    P.clear_caches()
    fast = _parse_all()
    saved = P.kind_of, P._fast_record
    P.kind_of, P._fast_record = (lambda shape: None), (lambda text, row, seen=None: None)
    try:
        P.clear_caches()
        grammar_only = _parse_all()
    finally:
        P.kind_of, P._fast_record = saved
        P.clear_caches()
    return fast, grammar_only


def test_fast_paths_read_every_corpus_program_as_the_grammar_alone(both):
    fast, grammar_only = both
    programs = instructions_read = records = 0
    for path in corpus():
        a, b = fast[path], grammar_only[path]
        assert type(a) is type(b), path
        if isinstance(a, str):  # refused: for the same reason, at the same place
            assert a == b, path
            continue
        programs += 1
        assert a == b, path
        assert [_everything(i) for i in a.instructions] == [_everything(i) for i in b.instructions], path
        assert [p.line for p in a.positions] == [p.line for p in b.positions], path
        assert [[v.text for g in p.groups for v in g.values] for p in a.positions] == \
            [[v.text for g in p.groups for v in g.values] for p in b.positions], path
        for ins in a.instructions:
            if ins.build is not None:
                lark_tree = P.grammar().parse(ins.text, start="statement")
                assert ins.op == instructions.lower(lark_tree), ins.text
                instructions_read += 1
        records += len(a.positions)
    assert programs >= 60 and instructions_read > 4000 and records > 1000


def test_every_corpus_record_goes_the_fast_way():
    """The common /POS record is read without the grammar: lark is not where the time goes."""
    P.clear_caches()
    for path in corpus():
        try:
            P.parse_file(path)
        except ParseError:
            continue
    assert P._template.cache_info().currsize <= 2  # the German listing's KONFIG records: refused before /POS


def _program(mn: str, pos: str = "") -> str:
    return f"/PROG  T\n/MN\n{mn}\n/POS\n{pos}\n/END\n"


RECORD = "P[1]{\n   GP1:\n\tUF : 0, UT : 1,\n\tJ1=  0.000 deg,\tJ2=  0.000 deg,\tJ3=  0.000 deg\n};"


@pytest.mark.parametrize("stray, row", [("junk", 10), ("\n\n  ;", 12)])
def test_text_between_records_is_reported_at_its_own_line(stray, row):
    text = _program("   1:  R[1]=1 ;", f"{RECORD}\n{stray}\n{RECORD.replace('P[1]', 'P[2]')}")
    with pytest.raises(ParseError, match="outside any") as err:
        P.parse_text(text, "T.LS")
    assert (err.value.line, err.value.col) == (row, 1), str(err.value)


def test_a_bad_record_is_reported_before_stray_text_after_it():
    text = _program("   1:  R[1]=1 ;", "P[1]{\n   GP1:\n\tUF : 0, UT : 1,\n\tJ1=  0.000 dog\n};\njunk")
    with pytest.raises(ParseError, match="not a /POS record") as err:
        P.parse_text(text, "T.LS")
    assert (err.value.line, err.value.col) == (8, 13)  # at 'dog' in the record as written
    assert str(err.value).endswith("\n     J1=  0.000 dog\n                ^")


@pytest.mark.parametrize("mn, line, col, what", [
    ("   1:  R[1]=1 ;\n  junk\n   2:  R[2]=2 ;", 4, 1, "must start with 'N:'"),
    ("   1:  R[1]=1 ;\n\n   2:  R[2]=) ;", 5, 13, r"unexpected '\)'"),
    ("   1:  R[1]=1\n   2:  R[2]=2 ;", 3, 6, "not closed with ';'"),
    ("   1:  R[1]=1 ;\n   2:  R[2]=1", 4, 6, "not closed with ';'"),
    ("   1:J P[1] 100% FINE TB .1sec,P-SPS ;\n       1:  DO[1]=ON ;\n  ------ ;\n  ------", 6, 1,
     "must start with 'N:'"),
])
def test_mn_errors_name_the_line_the_column_and_what_was_expected(mn, line, col, what):
    with pytest.raises(ParseError, match=what) as err:
        P.parse_text(_program(mn), "T.LS")
    assert (err.value.line, err.value.col) == (line, col), str(err.value)
    assert str(err.value).startswith(f"T.LS:{line}:{col}:")


def test_equal_lines_give_equal_but_separate_instructions():
    program = P.parse_text(_program("   1:  WAIT 1.00(sec) ;\n   2:  WAIT 1.00(sec) ;\n10:   WAIT 1.00(sec) ;"))
    a, b, c = program.instructions
    assert a == b == c and (a.line, b.line, c.line) == (3, 4, 5) and (a.number, c.number) == (1, 10)
    assert c.col == a.col - 1  # the text's column as written in each line
    assert a.op == instructions.WaitTime(instructions.Number(1.0)) == c.op
    assert a.__dict__ is not b.__dict__


def test_point_logic_blocks_after_a_cached_line():
    mn = ("   1:J P[1] 100% FINE TB .1sec,P-SPS ;\n       1:  DO[1]=ON ;\n  ------ ;\n"
          "   2:J P[1] 100% FINE TB .1sec,P-SPS ;\n       1:  DO[2]=ON ;\n  ------ ;\n   3:  R[1]=1 ;")
    program = P.parse_text(_program(mn))
    first, second, third = program.instructions
    assert [line.text for line in first.logic] == ["DO[1]=ON "] and [line.text for line in second.logic] == ["DO[2]=ON "]
    assert third.logic == () and third.kind == "assignment"


def _is_section_line(line: str, name: str) -> bool:
    """The rule a section line follows, written out: '/' within the first four characters, the first word
    of the stripped line in any case equal to the name (/END may run on)."""
    if "/" not in line[:4] or not line.strip().startswith("/"):
        return False
    head = line.strip().split(" ")[0].upper()
    return head.startswith("/END") if name == "/END" else head == name


@pytest.mark.parametrize("line", ["/MN", "/mn", "   /MN", "    /MN", "\t/MN", "/MN  ", "/MN x", "/MN\tx", "/MNX",
                                  "x/MN", "//MN", "/MN\t", " \x0c/Mn", "/MN:"])
def test_a_section_line_is_found_by_the_rule_it_follows(line):
    text = f"/PROG  T\n{line}\n   1:  R[1]=1 ;\n /end of file\n"
    if _is_section_line(line, "/MN"):
        program = P.parse_text(text)
        assert [i.kind for i in program.instructions] == ["assignment"] and program.instructions[0].line == 3
    else:
        with pytest.raises(ParseError, match="no /MN section"):
            P.parse_text(text)
