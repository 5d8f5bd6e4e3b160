"""The parser's fast paths read what the grammar reads: every common statement shape the hand-written
patterns recognise is a statement of grammar.lark of the same kind, and every /POS record the regular
expressions read gives the record the grammar gives. (Speed itself is measured in benchmarks/tp.py.)"""

import itertools

import pytest

import armtwin.tp.parse as P
from armtwin.tp.fastpath import kind_of

from conftest import shared_path


def _corpus_programs():
    for path in sorted(shared_path("corpus", "tp").glob("*/*.LS")):
        try:
            yield path, P.parse_file(path)
        except Exception:
            continue


def test_recognised_shapes_are_statements_of_the_grammar_of_the_same_kind():
    recognised = 0
    for _, program in _corpus_programs():
        for ins in program.instructions:
            if ins.build is None:
                continue
            shape = P._INSTRUCTION_VARYING.sub(P._placeholder_of, ins.text)
            assert P.shape_of(ins.text) == shape, ins.text
            kind = kind_of(shape)
            if kind is not None:
                recognised += 1
                assert P.grammar().parse(shape, start="statement").data == kind, shape
    assert recognised > 4000


def test_every_corpus_instruction_reads_as_the_grammar_reads_it():
    """Kind and tree of every instruction of every corpus program that parses, against lark on its text."""
    compared = 0
    for _, program in _corpus_programs():
        for ins in program.instructions:
            if ins.build is None:
                continue
            tree = P.grammar().parse(ins.text, start="statement")
            assert (ins.kind, ins.tree) == (tree.data, tree), ins.text
            compared += 1
    assert compared > 3000


MOTIONS = ["J P[0] 0% FINE", "L PR[R[0:]] 0mm/sec CNT100", "L P[0:] R[0]mm/sec CNT R[0]", "J P[0] 0sec CD25",
           "L P[0] max_speed FINE"]
OPTIONS = ["ACC100", "PTH", "Offset,PR[0:]", "Tool_Offset", "TB 0sec,P-SPS", "TB 0sec,DO[0]=ON", "DB 0mm,P-SPS",
           "Skip,LBL[0]", "INC", "Wjnt", "RTCP", "ACC R[0]", "TB 0sec,CALL FOO", "DB 0mm,CALL FOO(0)",
           "Skip,LBL[0],PR[0]=LPOS", "VOFFSET,VR[0]", "TA R[0]sec,GO[0]=0"]


@pytest.mark.parametrize("motion", MOTIONS)
def test_every_option_combination_the_fast_path_takes_is_grammatical(motion):
    for options in itertools.chain.from_iterable(itertools.permutations(OPTIONS, n) for n in range(3)):
        shape = " ".join([motion, *options])
        assert kind_of(shape) == "motion"
        assert P.grammar().parse(shape, start="statement").data == "motion", shape


def test_unrecognised_or_invalid_shapes_go_to_the_grammar():
    for shape in ["J P[0] 0% FINE FINE", "L P[0] 0mm/sec", "R[0]=", "WAIT DI[0]=ON AND", "CALL END", "IF R[0]=0,"]:
        assert kind_of(shape) is None, shape


def test_fast_records_equal_the_grammar_records():
    fast = 0
    for path, _ in _corpus_programs():
        text = path.read_bytes().decode("latin-1")
        for m in P._POS_RECORD.finditer(text.split("/POS", 1)[-1]):
            record = P._fast_record(m.group(0), 1)
            if record is not None:
                fast += 1
                assert record == P._record(m.group(0), 1)
    assert fast > 1000


@pytest.mark.parametrize("options", [(), ("Tool_Offset,PR[0]",), ("Offset,PR[0:]", "ACC100"), ("INC",)])
def test_via_moves_the_fast_path_takes_are_grammatical(options):
    for point in ("P[0]", "PR[R[0]]"):
        shape = " ".join(["C", point, *options, point, "0mm/sec", "CNT100", *options])
        assert kind_of(shape) == "motion_via"
        assert P.grammar().parse(shape, start="statement").data == "motion_via", shape


def test_instructions_and_values_made_by_the_parser_equal_the_dataclasses():
    from dataclasses import fields

    from armtwin.tp.ast import (AxisValue, Instruction, PositionGroup, PositionRecord, read_axis_value,
                                read_instruction_from, read_position_group, read_position_record)

    prototype = dict(kind="motion", text="L P[1] 100mm/sec CNT100", build=None, continuation_at=5, logic=(),
                     trailing="x", typed=None, close=" ", continued=None)
    made = read_instruction_from(prototype, 3, 4, 5)
    built = Instruction("motion", "L P[1] 100mm/sec CNT100", 3, 4, 5, None, 5, (), "x", close=" ")
    assert made == built and hash(made) == hash(built)
    assert (made.line, made.col, made.number) == (3, 4, 5) and "line" not in prototype
    assert set(vars(made)) == {f.name for f in fields(Instruction)}
    assert made != read_instruction_from(dict(prototype, trailing=""), 3, 4, 5)
    other = read_instruction_from(prototype, 7, 1, None)
    assert other == made and other.line == 7 and made.line == 3  # each instruction has its own fields
    value = read_axis_value("X", 1.5, "mm", "1.500")
    assert value == AxisValue("X", 1.5, "mm", "1.500")
    assert [getattr(value, f.name) for f in fields(AxisValue)] == ["X", 1.5, "mm", "1.500"]
    group = read_position_group(1, 2, None, "N U T, 0, 0, 0", (value,))
    assert group == PositionGroup(1, 2, None, "N U T, 0, 0, 0", (value,))
    assert [getattr(group, f.name) for f in fields(PositionGroup)] == [1, 2, None, "N U T, 0, 0, 0", (value,)]
    record = read_position_record(4, "HOME", (group,), 12)
    assert record == PositionRecord(4, "HOME", (group,), 12) and record.line == 12
    assert record != read_position_record(4, "", (group,), 12)
    assert [getattr(record, f.name) for f in fields(PositionRecord)] == [4, "HOME", (group,), 12]


ATOMS = ["R[0]", "DI[0]", "PR[0,0]", "PR[R[0],0:]", "$A.$B", "$A[0]", "ON", "OFF", "LPOS", "0", "(-0)", "''",
         "SR[R[0]]", "TIMER[0]", "VR[0]", "AR[0]", "P[0]", "ERR_NUM"]
JOINERS = ["+", "-", "*", "/", " DIV ", " MOD ", "=", "<>", "<=", ">=", "<", ">", " AND ", " OR "]
FRAMES = [("R[0]={}", "assignment"), ("DO[0]={}", "io_set"), ("IF {} THEN", "if_then"), ("WAIT {}", "wait_condition"),
          ("IF {},JMP LBL[0]", "if_stmt"), ("IF {},R[0]=({})", "if_stmt"), ("FOR R[0]={} TO 0", "for_stmt"),
          ("SKIP CONDITION {}", "condition_stmt"), ("$A={}", "assignment")]


def _expressions():
    from hypothesis import strategies as st

    def grow(inner):
        return st.one_of(st.builds(lambda a, j, b: a + j + b, inner, st.sampled_from(JOINERS), inner),
                         st.builds(lambda a: f"({a})", inner), st.builds(lambda a: f"!{a}", inner))
    return st.recursive(st.sampled_from(ATOMS), grow, max_leaves=8)


def _tokens():
    from hypothesis import strategies as st

    return st.lists(st.sampled_from(ATOMS + JOINERS + ["(", ")", "!"]), min_size=1, max_size=7).map("".join)


@pytest.mark.parametrize("tokens", [_expressions, _tokens], ids=["structured", "any-order"])
def test_framed_expressions_the_fast_path_takes_are_statements_of_the_grammar(tokens):
    """What the expression automaton accepts, in every frame, lark parses as a statement of the same kind
    (what it refuses goes to lark: it may be valid, it is never wrongly taken)."""
    from hypothesis import given, settings, strategies as st
    from lark.exceptions import UnexpectedInput

    taken = []

    @settings(max_examples=400, deadline=None, database=None)
    @given(tokens(), st.sampled_from(FRAMES))
    def check(expression, frame):
        template, kind = frame
        shape = template.format(expression, expression)
        if kind_of(shape) is None:
            return
        try:
            tree = P.grammar().parse(shape, start="statement")
        except UnexpectedInput:
            raise AssertionError(f"taken but not grammatical: {shape}") from None
        assert tree.data == kind_of(shape) == kind, shape
        taken.append(shape)

    check()
    assert len(taken) > 20
