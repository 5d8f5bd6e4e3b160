"""The typed syntax tree of a TP program, with source positions.

Instructions keep their canonical text (tokens as written, runs of white space between them folded to one
space) and their lark tree; positions keep their values as numbers. Source positions (`line`, `col`) and the
TP line numbers as written are not part of equality, so parse(write(parse(f))) == parse(f) compares content.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable

#: Instruction kinds that are not statements of the grammar.
BLANK, REMARK, COMMENTED, DASH_COMMENT = "blank", "remark", "commented", "dash_comment"
COMMENT_KINDS = (BLANK, REMARK, COMMENTED, DASH_COMMENT)
#: A listing line the pendant left with a placeholder (JMP LBL[...], UTOOL_NUM=Constant).
UNFINISHED = "unfinished"


@dataclass(frozen=True)
class PointLogicLine:
    """A line of a TB/DB … P-SPS or POINT_LOGIC block, kept as written (its own numbering from 1)."""

    number: int
    text: str


@dataclass(frozen=True)
class Instruction:
    """One logical /MN instruction: its kind (the grammar rule or a comment kind) and canonical text."""

    kind: str
    text: str
    line: int = field(default=0, compare=False)
    col: int = field(default=1, compare=False)
    number: int | None = field(default=None, compare=False)
    build: Callable[[str], Any] | None = field(default=None, compare=False, repr=False)  # text -> tree
    continuation_at: int | None = None  # where a C move's second point starts in `text`
    logic: tuple[PointLogicLine, ...] = ()
    trailing: str = ""  # text after the ';' (tolerated, warned about)
    typed: Any = field(default=None, compare=False, repr=False)  # the typed instruction of a program built in memory
    close: str | None = field(default=None, compare=False)  # the white space before ';' as written
    continued: str | None = field(default=None, compare=False)  # white space ending the first of two lines

    @cached_property
    def tree(self):
        """The lark tree of the statement (built when first asked for; None for comments and blanks)."""
        return self.build(self.text) if self.build is not None else None

    @cached_property
    def op(self):
        """The typed instruction (tp/instructions.py) the checker and the virtual controller work from."""
        from armtwin.tp import instructions

        if self.typed is not None:
            return self.typed
        if self.kind in COMMENT_KINDS:
            return instructions.NoOp()
        if self.kind == UNFINISHED:
            return instructions.Unfinished(self.text)
        if self.tree is None:
            from armtwin.tp.parse import parse_instruction

            return parse_instruction(self.text).op
        return instructions.lower(self.tree)


_new = object.__new__
_set = object.__setattr__


def read_instruction_from(fields: dict, line: int, col: int, number: int | None) -> Instruction:
    """The Instruction of `fields` (its fields, what the parser keeps of a line it has read before; line, col
    and number, if there, replaced) at `line`, `col`, `number`: the fields set at once as the instance's
    __dict__ (the frozen dataclass's __init__ sets them one object.__setattr__ at a time, at several times the
    cost); equal to the Instruction of the same fields (tests/test_tp_parse_speed.py)."""
    ins = _new(Instruction)
    d = fields.copy()
    d["line"], d["col"], d["number"] = line, col, number
    _set(ins, "__dict__", d)
    return ins


@dataclass(frozen=True, slots=True)
class AxisValue:
    """X = 1.0 mm: a component name, its value (None when uninitialised, '****'), its unit."""

    name: str
    value: float | None
    unit: str
    text: str = field(default="", compare=False)  # as written, reused by the writer while the value is unchanged


def read_axis_value(name: str, value: float | None, unit: str, text: str) -> AxisValue:
    """AxisValue(name, value, unit, text), its slots set directly (the frozen dataclass's __init__ sets the same
    through a call more; one per /POS value). Slots, no instance dict: fewer objects for the collector."""
    v = _new(AxisValue)
    _set(v, "name", name)
    _set(v, "value", value)
    _set(v, "unit", unit)
    _set(v, "text", text)
    return v


@dataclass(frozen=True, slots=True)
class PositionGroup:
    """One motion group of a P[] record: UF, UT (None for 'F'), CONFIG (None in joint representation)."""

    group: int
    uf: int | None
    ut: int | None
    config: str | None
    values: tuple[AxisValue, ...]

    @property
    def cartesian(self) -> bool:
        return any(v.name in ("X", "RX") for v in self.values)

    @property
    def initialised(self) -> bool:
        return self.uf is not None and self.ut is not None and all(v.value is not None for v in self.values)

    def value(self, name: str) -> float | None:
        for v in self.values:
            if v.name == name:
                return v.value
        raise KeyError(name)


@dataclass(frozen=True, slots=True)
class PositionRecord:
    """P[index:comment]{ groups };"""

    index: int
    comment: str
    groups: tuple[PositionGroup, ...]
    line: int = field(default=0, compare=False)


def read_position_group(group: int, uf: int | None, ut: int | None, config: str | None,
                        values: tuple[AxisValue, ...]) -> PositionGroup:
    """PositionGroup(group, uf, ut, config, values), its slots set directly, as read_axis_value."""
    g = _new(PositionGroup)
    _set(g, "group", group)
    _set(g, "uf", uf)
    _set(g, "ut", ut)
    _set(g, "config", config)
    _set(g, "values", values)
    return g


def read_position_record(index: int, comment: str, groups: tuple[PositionGroup, ...], line: int) -> PositionRecord:
    """PositionRecord(index, comment, groups, line), its slots set directly, as read_axis_value."""
    r = _new(PositionRecord)
    _set(r, "index", index)
    _set(r, "comment", comment)
    _set(r, "groups", groups)
    _set(r, "line", line)
    return r


@dataclass(frozen=True)
class Attribute:
    """A /ATTR entry, KEY = value; or the TCD block as key 'TCD' with its (name, value) items."""

    key: str
    value: str
    items: tuple[tuple[str, str], ...] = ()
    text: str = field(default="", compare=False)  # the lines as written, reused by the writer


@dataclass(frozen=True)
class Program:
    """A parsed .LS file."""

    name: str
    subtype: str
    attributes: tuple[Attribute, ...]
    appl: tuple[str, ...] | None
    instructions: tuple[Instruction, ...]
    positions: tuple[PositionRecord, ...]
    has_pos: bool = True
    source: str = field(default="<tp>", compare=False)
    crlf: bool = field(default=True, compare=False)
    header: str = field(default="", compare=False)  # the /PROG line as written
    unnumbered: tuple[str, str] | None = field(default=None, compare=False)  # (' :', ' ') of an upload listing

    def attribute(self, key: str) -> str | None:
        for a in self.attributes:
            if a.key == key:
                return a.value
        return None

    def position(self, index: int) -> PositionRecord | None:
        for p in self.positions:
            if p.index == index:
                return p
        return None
