"""Read ASCII TP (.LS) as controllers write it: the line structure here, the syntax in grammar.lark.

The file is Latin-1 with CRLF or LF. Sections come in the order /PROG, /ATTR, /APPL, /MN, /POS, /END.
/MN lines are `N:` numbered (or `:` only, as generators and TP+ write them); a line that starts with `:` while
the previous instruction has no `;` yet continues it (the second point of a C move); lines numbered in a
wider field after a TB/DB … P-SPS or POINT_LOGIC motion belong to its point-logic block, closed by `------`.
Remarks (`!`), commented-out instructions (`//`) and blank lines are kept. Listings in another pendant
language than English are refused with a clear error.
"""

from __future__ import annotations

import gc
import re
from contextlib import contextmanager
from functools import lru_cache, partial
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import LarkError, UnexpectedInput

from armtwin.errors import ParseError
from armtwin.tp.fastpath import kind_of
from armtwin.tp.ast import (
    BLANK,
    COMMENTED,
    DASH_COMMENT,
    REMARK,
    UNFINISHED,
    Attribute,
    AxisValue,
    Instruction,
    PointLogicLine,
    PositionGroup,
    PositionRecord,
    Program,
    read_axis_value,
    read_instruction_from,
    read_position_group,
    read_position_record,
)

SECTIONS = ("/PROG", "/ATTR", "/APPL", "/MN", "/POS", "/END")
#: A section's line: up to three blanks, the name in any case, then the end of the line or a space (/END may
#: run on: /END_OF_FILE). The name is looked for (a literal '/' the search skips to), then what is around it.
_SECTION = re.compile(r"/(PROG|ATTR|APPL|MN|POS|END)", re.I)
_SECTION_TAIL = re.compile(r"[^\S\n]*$| ", re.M)  # `[^\S\n]` is white space within one line
_LINE = re.compile(r"^(\s*)(\d*)\s*:(.*)$")
#: A /POS record: from P[...]{ to the first '}' that ';' follows (the loop unrolled: no step per character).
_POS_RECORD = re.compile(r"P\[[^\]]*\]\s*\{[^}]*(?:\}(?!\s*;)[^}]*)*\}\s*;")
#: Words only a non-English pendant prints (German listings: tp-format.md §3).
_FOREIGN = re.compile(r"\b(WENN|WARTE|AUFRUF|BENUTZER_NUM|WKZ_NUM|TRAGLST|ZEIT VOR|WEG VOR|KOMMENTAR|ZEILEN|"
                      r"SCHUTZ|KONFIG|SPRUNG|MARKE)\b|\[&\]|=\(?(AN|AUS)\)?\s*;")
#: Where a match of _FOREIGN may start: each of its matches starts with a match of this alternation of
#: literals, which the regular expression engine scans for quickly (it tries only where a first letter fits).
_FOREIGN_START = re.compile(r"WENN|WARTE|AUFRUF|BENUTZER_NUM|WKZ_NUM|TRAGLST|ZEIT VOR|WEG VOR|KOMMENTAR|ZEILEN|"
                            r"SCHUTZ|KONFIG|SPRUNG|MARKE|\[&\]|=\(?A[NU]")
#: CALL/RUN with arguments the grammar does not type (vendor macros: CALL VW_USER(Basic1, ,EIN/AUS=ON)).
_RAW_CALL = re.compile(r"^(CALL|RUN)\s+(-?[A-Za-z_][A-Za-z0-9_]*)\s*\((.*)\)$")
#: What the pendant leaves in a line whose operands were never filled in (JMP LBL[...], UTOOL_NUM=Constant).
_REMARK_AFTER = re.compile(r";\s*!")
_PLACEHOLDER = re.compile(r"\.\.\.|\bConstant\b")


@lru_cache(maxsize=1)
def grammar() -> Lark:
    """The LALR parser of grammar.lark (statements and /POS records); lark keeps its analysis of the grammar in
    a file of the temporary folder, keyed by the grammar's hash, so later runs load it instead of building it."""
    text = (resources.files("armtwin") / "tp" / "grammar.lark").read_text(encoding="utf-8")
    return Lark(text, start=["statement", "pos_record"], parser="lalr", lexer="contextual",
                keep_all_tokens=True, cache=True)


#: Spans of an instruction that are single tokens and may hold white space or vary between lines of one
#: shape: messages, strings, bracket comments; then the numbers (unsigned: a '-' is a token of its own).
_INSTRUCTION_VARYING = re.compile(r"MESSAGE\[[^\r\n]*\]|'[^'\r\n]*'|:[^\]\r\n]*(?=\])|"
                                  r"(?<![A-Za-z0-9_.])(?:\d+\.?\d*|\.\d+)")
_SPACE = re.compile(r"[ \t]+")


def canonical_text(content: str) -> str:
    """The instruction as written with every run of white space between tokens folded to one space (white
    space inside messages, strings and comments is kept): tokens never contain white space otherwise."""
    out, last = [], 0
    for m in _INSTRUCTION_VARYING.finditer(content):
        out.append(_SPACE.sub(" ", content[last:m.start()]))
        out.append(m.group(0))
        last = m.end()
    out.append(_SPACE.sub(" ", content[last:]))
    return "".join(out).strip()


@lru_cache(maxsize=8192)
def _shape_tree(shape: str):
    """Parse one instruction shape (cached: lines of one shape differ only in numbers and comments)."""
    return grammar().parse(shape, start="statement")


_FILLED = ("INT", "NUMBER", "BRACKET_COMMENT", "STRING", "MESSAGE")


def _fill(tree, values: list[str]):
    it = iter(values)

    def fill(node):
        if isinstance(node, Token):
            if node.type in _FILLED:
                value = next(it)
                return Token(node.type, ("-" + value) if node.type == "NUMBER" and str(node).startswith("-") else value)
            return node
        return Tree(node.data, [fill(c) for c in node.children])

    return fill(tree)


#: The numbers of an instruction alone, and its textual spans (messages, strings, comments) alone.
_NUMBER = re.compile(r"(?<![A-Za-z0-9_.])(?:\d+\.?\d*|\.\d+)")
_COMMENT = re.compile(r":[^\]\r\n]*(?=\])")


def shape_of(text: str) -> str:
    """The instruction with its numbers replaced by 0, strings by '', comments by ':' and messages by
    MESSAGE[]. Without strings and messages the spans are replaced by two template substitutions (comments
    first, then numbers: equal to the one pass of _INSTRUCTION_VARYING, as numbers never hold ':')."""
    if "'" in text or "MESSAGE" in text:
        return _INSTRUCTION_VARYING.sub(_placeholder_of, text)
    return _NUMBER.sub("0", _COMMENT.sub(":", text) if ":" in text else text)


def _filled(shape: str, text: str):
    """The tree of `text`: the grammar's tree of its shape with the values of `text` put back."""
    return _fill(_shape_tree(shape), _INSTRUCTION_VARYING.findall(text))


@lru_cache(maxsize=8192)
def _shape_kind(shape: str) -> tuple[str, partial]:
    """(grammar rule, tree builder of a text of this shape) of an instruction shape: the fast path's rule
    (tp/fastpath.py), else lark's (which raises UnexpectedInput for a shape that is no statement); cached, as
    many lines share a shape, and so do their builders (one object a shape, not one a line)."""
    kind = kind_of(shape)
    if kind is None:
        layout = _shape_tree(shape)
        kind = str(layout.data) if isinstance(layout, Tree) else "empty"
    return kind, partial(_filled, shape)


def _classify(stripped: str) -> tuple[str, str, object, int | None]:
    """(kind, canonical text, tree builder, continuation column) of a statement's stripped text; the tree is
    filled in when first used."""
    text = canonical_text(stripped) if ("  " in stripped or "\t" in stripped) else stripped
    shape = shape_of(text)
    try:
        kind, build = _shape_kind(shape)
    except UnexpectedInput:
        if _PLACEHOLDER.search(stripped):
            return UNFINISHED, canonical_text(stripped), None, None
        raw = _RAW_CALL.match(stripped)
        if raw:
            return ("call" if raw.group(1) == "CALL" else "run", f"{raw.group(1)} {raw.group(2)}({raw.group(3)})",
                    None, None)
        grammar().parse(text, start="statement")  # raises with the real text's column
        raise
    at = None
    if kind == "motion_via":
        # the second point is the second P[ or PR[ that follows a space (options attach theirs by ',')
        at = [m.start() for m in re.finditer(r" (P|PR)\[", text)][1] + 1
    return kind, text, build, at


def _fields(content: str, source: str, line: int, col: int) -> tuple:
    """(kind, text, col, build, continuation column) of one instruction's content."""
    stripped = content.strip()
    offset = col + len(content) - len(content.lstrip())
    if not stripped:
        return BLANK, "", offset, None, None
    first = stripped[0]
    if first == "!":
        return REMARK, content.lstrip()[1:], offset, None, None  # trailing blanks are kept
    if first in "/-" and stripped[:2] in ("//", "--"):
        return (COMMENTED, content.lstrip()[2:], offset, None, None) if first == "/" else \
            (DASH_COMMENT, stripped[2:], offset, None, None)
    try:
        kind, text, build, at = _classify(stripped)
    except UnexpectedInput as exc:
        column = getattr(exc, "column", 1) or 1
        found = getattr(exc, "token", None)
        what = f"unexpected '{found}'" if found is not None and str(found) else "unexpected end of instruction"
        raise ParseError(source, line, offset + column - 1, f"{what}: not a TP instruction armtwin knows",
                         stripped) from None
    except LarkError as exc:
        raise ParseError(source, line, offset, f"cannot parse: {exc}", stripped) from None
    return kind, text, offset, build, at


@lru_cache(maxsize=65536)
def _single_line(body: str) -> dict:
    """The fields of the Instruction of a one-line instruction `body` (what follows the line number's ':'),
    `col` the offset of its text in `body`, `line` and `number` to be set; cached by the line: programs repeat
    their lines (blank lines, WAIT, DO[n]=ON, moves to the same point). One dict a line, nothing around it:
    the fewer objects a parse leaves, the less the cyclic garbage collector walks afterwards."""
    content, trailing = _body(body)
    kind, text, offset, build, at = _fields(content, "", 0, 0)
    close = content[len(content.rstrip()):] if content.strip() else None
    return {"kind": kind, "text": text, "line": 0, "col": offset, "number": None, "build": build,
            "continuation_at": at, "logic": (), "trailing": trailing, "typed": None, "close": close,
            "continued": None}


def _opens_logic(kind: str, text: str) -> bool:
    """Whether a point-logic block follows the instruction (a TB/DB … P-SPS or POINT_LOGIC motion)."""
    return kind.startswith("motion") and ("P-SPS" in text or "POINT_LOGIC" in text)


def clear_caches() -> None:
    """Forget every line, shape and /POS layout read so far (the grammar itself stays built): the next parse
    is a cold one, as benchmarks/tp.py measures it."""
    for cache in (_shape_tree, _shape_kind, _single_line, _layout, _template):
        cache.cache_clear()


def parse_instruction(content: str, source: str = "<tp>", line: int = 0, col: int = 1) -> Instruction:
    """One instruction's text (between the line number's ':' and the ';')."""
    kind, text, offset, build, at = _fields(content, source, line, col)
    return Instruction(kind, text, line, offset, build=build, continuation_at=at)


def parse_file(path: str | Path) -> Program:
    """Parse an .LS file (Latin-1, CRLF or LF)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ParseError(str(path), 0, 0, f"cannot read the file: {exc.strerror}") from None
    return parse_text(data.decode("latin-1"), str(path))


@contextmanager
def _no_cycle_collection():
    """Python's cyclic garbage collector held off while a program is built: a parse makes thousands of small
    objects and no reference cycles, and each collection the allocations trigger walks every object the
    process holds (a loaded robot and cell, numba's types). Restored on leaving, whatever happens."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def parse_text(text: str, source: str = "<tp>") -> Program:
    """Parse the text of a TP program."""
    with _no_cycle_collection():
        return _parse_text(text, source)


def _parse_text(text: str, source: str) -> Program:
    crlf = 2 * text.count("\r\n") > text.count("\n")  # the line ending most lines use
    text_lf = text.replace("\r\n", "\n").replace("\r", "\n")
    lines = text_lf.split("\n")
    starts, row, counted = {}, 0, 0
    for m in _SECTION.finditer(text_lf):
        lead = text_lf[text_lf.rfind("\n", 0, m.start()) + 1:m.start()]
        head = "/" + m.group(1).upper()
        if len(lead) > 3 or (lead and not lead.isspace()) or (head != "/END" and not _SECTION_TAIL.match(text_lf, m.end())):
            continue
        row += text_lf.count("\n", counted, m.start())
        counted = m.start()
        starts.setdefault(head, row)
    if "/PROG" not in starts:
        raise ParseError(source, 1, 1, "not a TP program: no /PROG line (an .LS file can also be a listing or a log)",
                         lines[0][:80] if lines else "")
    if "/MN" not in starts:
        raise ParseError(source, starts["/PROG"] + 1, 1, "no /MN section")
    foreign = _foreign_word(text_lf, sum(len(line) + 1 for line in lines[:starts["/PROG"]]))
    if foreign:
        row = text[:text.find(foreign.group(0))].count("\n") + 1
        raise ParseError(source, row, 1, f"unsupported listing language: '{foreign.group(0).strip()}' is a German pendant "
                                         "word; export the program with the pendant set to English")
    order = sorted((i, name) for name, i in starts.items())
    span = {name: (i + 1, order[k + 1][0] if k + 1 < len(order) else len(lines)) for k, (i, name) in enumerate(order)}
    prog_words = lines[starts["/PROG"]].split()
    name = prog_words[1] if len(prog_words) > 1 else ""
    subtype = prog_words[2] if len(prog_words) > 2 else ""
    attributes = _attributes(lines, *span["/ATTR"], source) if "/ATTR" in span else ()
    appl = tuple(lines[slice(*span["/APPL"])]) if "/APPL" in span else None
    instructions = _main(lines, *span["/MN"], source)
    positions = _positions(lines, *span["/POS"], source) if "/POS" in span else ()
    return Program(name, subtype, attributes, appl, instructions, positions, has_pos="/POS" in span,
                   source=source, crlf=crlf, header=lines[starts["/PROG"]],
                   unnumbered=_unnumbered(lines, *span["/MN"], instructions))


def _foreign_word(text: str, start: int) -> re.Match | None:
    """The first match of _FOREIGN in `text` from `start`: tried only where _FOREIGN_START matches."""
    hint = _FOREIGN_START.search(text, start)
    while hint is not None:
        found = _FOREIGN.match(text, hint.start())
        if found is not None:
            return found
        hint = _FOREIGN_START.search(text, hint.start() + 1)
    return None


def _attributes(lines, start, stop, source) -> tuple[Attribute, ...]:
    out, pending, first = [], "", start
    for i in range(start, stop):
        line = lines[i].strip()
        if not line:
            continue
        if not pending:
            first = i
            raw = []
        raw.append(lines[i])
        pending = f"{pending} {line}".strip()
        if not pending.endswith(";"):
            continue
        body = pending[:-1]
        if body.upper().startswith("TCD:"):
            items = []
            for part in body[4:].split(","):
                key, sep, value = part.partition("=")
                if not sep:
                    raise ParseError(source, first + 1, 1, "a TCD item needs KEY = value", part.strip())
                items.append((key.strip(), value.strip()))
            out.append(Attribute("TCD", "", tuple(items), "\n".join(raw)))
        else:
            key, sep, value = body.partition("=")
            if not sep:
                raise ParseError(source, first + 1, 1, "an /ATTR line needs KEY = value;", pending)
            out.append(Attribute(key.strip(), value.strip(), (), "\n".join(raw)))
        pending = ""
    if pending:
        raise ParseError(source, first + 1, 1, "an /ATTR entry is not closed with ';'", pending)
    return tuple(out)


#: One /MN line: (indent, number, ':', text after it), or the whole line when it has no 'N:' (white space,
#: the '------' that closes a point-logic block, or a wrong line). `[^\S\n]` is \s within one line.
_MN_LINE = re.compile(r"^([^\S\n]*)(\d*)[^\S\n]*(:)(.*)$|^(.*)$", re.M)


def _main(lines, start, stop, source) -> tuple[Instruction, ...]:
    out: list[Instruction] = []
    pending = None  # (number, text, line, col) of an instruction still waiting for its ';'
    split = continued = None  # where the instruction's text continues on the next line, in its canonical text
    logic: list[PointLogicLine] | None = None
    append = out.append
    for i, (indent, number, colon, body, other) in enumerate(_MN_LINE.findall("\n".join(lines[start:stop])), start):
        if not colon:  # no 'N:' prefix: white space, the end of a point-logic block, or a wrong line
            stripped = other.strip()
            if not stripped:
                continue
            if logic is not None and stripped.startswith("------"):
                out[-1] = _with_logic(out[-1], tuple(logic))
                logic = None
                continue
            raise ParseError(source, i + 1, 1, "an /MN line must start with 'N:' (or ':')", stripped)
        if logic is not None:
            if number and len(indent) + len(number) >= 6:
                logic.append(PointLogicLine(int(number), _body(body)[0].lstrip()))
                continue
            out[-1] = _with_logic(out[-1], tuple(logic))
            logic = None
        if pending is None and ";" in body:  # the instruction is this one line: read as every equal line is read
            try:
                fields = _single_line(body)
            except ParseError:
                _fields(_body(body)[0], source, i + 1, len(indent) + len(number) + 2)  # raises it again, located
                raise
            append(read_instruction_from(fields, i + 1, len(indent) + len(number) + 2 + fields["col"],
                                         int(number) if number else None))
            if ("P-SPS" in body or "POINT_LOGIC" in body) and _opens_logic(fields["kind"], fields["text"]):
                logic = []  # (the line holds the words its text does, and more: looked for in it first)
            continue
        if pending is not None and not number:
            number0, text0, line0, col0 = pending
            if split is None and text0.strip():
                split = len(canonical_text(text0.strip())) + 1
                continued = text0[len(text0.rstrip()):]
            text0 = f"{text0} {body.strip()}"
            pending = (number0, text0, line0, col0)
        else:
            if pending is not None:
                raise ParseError(source, pending[2], pending[3], "instruction not closed with ';'", pending[1].strip())
            pending = (int(number) if number else None, body, i + 1, len(indent) + len(number) + 2)
            split = continued = None
        number0, text0, line0, col0 = pending
        if ";" not in text0:
            continue
        content, trailing = _body(text0)
        last = _body(body)[0]
        kind, text, offset, build, at = _fields(content, source, line0, col0)
        if split is not None and split < len(text):
            at = split
        out.append(Instruction(kind, text, line0, offset, number0, build, at, (), trailing,
                               close=last[len(last.rstrip()):] if last.strip() else None,
                               continued=continued if at is not None else None))
        pending = None
        if _opens_logic(kind, text):
            logic = []
    if pending is not None:
        raise ParseError(source, pending[2], pending[3], "instruction not closed with ';'", pending[1].strip())
    if logic is not None:
        out[-1] = _with_logic(out[-1], tuple(logic))
    return tuple(out)


def _unnumbered(lines, start, stop, instructions) -> tuple[str, str] | None:
    """(the prefix up to ':', the gap after it on a non-motion line) of a listing whose lines carry no
    numbers (`    :  R[1]=1 ;` as generators and TP+ write them), or None."""
    if not instructions or any(ins.number is not None for ins in instructions):
        return None
    prefix, gap = None, "  "
    for i in range(start, stop):
        m = _LINE.match(lines[i])
        if not m:
            continue
        body = m.group(3)
        prefix = prefix or m.group(1) + ":"
        if body.strip() and body.strip()[0] not in "JLCA;":
            gap = body[:len(body) - len(body.lstrip())]
            break
    return (prefix, gap) if prefix is not None else None


def _body(text: str) -> tuple[str, str]:
    """Content before the instruction's ';' and what follows it. The ';' is the last one, unless text
    follows it that is itself a remark (`; ! note`)."""
    if text[-1:] == ";" and "!" not in text:
        return text[:-1], ""
    remark = _REMARK_AFTER.search(text) if "!" in text else None
    if remark:
        return text[:remark.start()], text[remark.start() + 1:].strip()
    cut = text.rfind(";")
    return text[:cut], text[cut + 1:].strip()


def _with_logic(ins: Instruction, logic) -> Instruction:
    return Instruction(ins.kind, ins.text, ins.line, ins.col, ins.number, ins.build, ins.continuation_at, logic,
                       ins.trailing, close=ins.close, continued=ins.continued)


#: The parts of a /POS record that vary between records of one layout: numbers, CONFIG strings, comments.
_VARYING = re.compile(r"'[^'\n]*'|:[^\]\n]*(?=\])|(?<![A-Za-z0-9_.])-?(?:\d+\.?\d*|\.\d+)|\*+")


@lru_cache(maxsize=4096)
def _layout(shape: str) -> Tree:
    """The parse tree of a record layout (its varying parts replaced by placeholders), cached: a program's
    records share a few layouts, so the grammar checks each layout once."""
    return grammar().parse(shape, start="pos_record")


@lru_cache(maxsize=4096)
def _template(shape: str) -> tuple:
    """What each varying value of a record layout is, in order: ('index'|'comment'|'uf'|'ut'|'config', group)
    or ('axis', group, name, unit); checked against grammar.lark once per layout."""
    tree = _layout(shape)
    slots = []
    for token in tree.children:
        if isinstance(token, Token) and token.type in ("INT", "POS_COMMENT"):
            slots.append(("index" if token.type == "INT" else "comment", 0))
    for k, g in enumerate(c for c in tree.children if isinstance(c, Tree)):
        for part in g.children:
            if not isinstance(part, Tree):
                continue
            if part.data == "frame_field":
                if str(part.children[2]) != "F":
                    slots.append((str(part.children[0]).lower(), k))
            elif part.data == "config_field":
                slots.append(("config", k))
            elif part.data == "pos_values":
                for v in (c for c in part.children if isinstance(c, Tree)):
                    slots.append(("axis", k, str(v.children[0]), str(v.children[3])))
    groups = tuple(int(str(next(t for t in g.children if isinstance(t, Token) and t.type == "GROUP"))[2:-1])
                   for g in tree.children if isinstance(g, Tree))
    return tuple(slots), groups


def _record(text: str, row: int) -> PositionRecord:
    """A /POS record: its layout checked by the grammar (cached), its values read in the layout's order."""
    values = _VARYING.findall(text)
    shape = re.sub(r"[ \t]+", " ", _VARYING.sub(lambda m: _placeholder(m.group(0)), text))
    slots, groups = _template(shape)
    index, comment = 0, ""
    frames = [{"uf": None, "ut": None, "config": None, "values": []} for _ in groups]
    for slot, value in zip(slots, values):
        what = slot[0]
        if what == "index":
            index = int(value)
        elif what == "comment":
            comment = value[1:]
        elif what in ("uf", "ut"):
            frames[slot[1]][what] = int(value)
        elif what == "config":
            frames[slot[1]]["config"] = value[1:-1]
        else:
            number = None if value.startswith("*") else float(value)
            frames[slot[1]]["values"].append(AxisValue(slot[2], number, slot[3], value))
    return PositionRecord(index, comment, tuple(PositionGroup(n, f["uf"], f["ut"], f["config"], tuple(f["values"]))
                                                for n, f in zip(groups, frames)), row)


def _placeholder_of(m: re.Match) -> str:
    return _placeholder(m.group(0))


def _placeholder(part: str) -> str:
    """What a varying part becomes in a shape: an empty message, string or comment, '*' or the number 0."""
    if part.startswith("MESSAGE["):
        return "MESSAGE[]"
    if part.startswith("'"):
        return "''"
    if part.startswith(":"):
        return ":"
    if part.startswith("*"):
        return "*"
    return "0"


#: The common /POS record written out, read without the grammar: header, groups (UF, UT, CONFIG), their values
#: one by one (a ',' between two values is optional, as in the grammar), end. It accepts a subset of what
#: grammar.lark's pos_record accepts (white space is space, tab, CR or LF: the grammar ignores no other) and
#: reads the same values; any other record goes through the grammar.
_W = r"[ \t\r\n]*"
_FAST_HEAD = re.compile(rf"P\[(\d+)(:[^\]\r\n]*)?\]{_W}\{{")
_FAST_GROUP = re.compile(rf"{_W}GP(\d+):{_W}UF{_W}:{_W}(\d+|F){_W},{_W}UT{_W}:{_W}(\d+|F){_W},"
                         rf"(?:{_W}CONFIG{_W}:{_W}'([^'\r\n]*)'{_W},?)?")
_FAST_VALUE = r"(R?[XYZWPR]|[JE]\d+)" + _W + "=" + _W + r"(-?(?:\d+\.?\d*|\.\d+)|\*+)" + _W + "(mm|deg)"
_FAST_FIRST = re.compile(_W + _FAST_VALUE)
_FAST_NEXT = re.compile(_W + ",?" + _W + _FAST_VALUE)
_FAST_END = re.compile(rf"{_W}\}}{_W};")


def _fast_record(text: str, row: int, seen: dict | None = None) -> PositionRecord | None:
    """The record read by the regular expressions above, or None when it is not of that common form. `seen`
    holds the values already read, by (name, text, unit): records repeat values (0.000 deg, 180.000 deg),
    and a value, immutable, is made once."""
    seen = {} if seen is None else seen
    head = _FAST_HEAD.match(text)
    if head is None:
        return None
    pos, groups = head.end(), []
    g = _FAST_GROUP.match(text, pos)
    while g is not None:
        n, uf, ut, config = g.groups()
        items = []
        v = _FAST_FIRST.match(text, g.end())
        pos = g.end()
        while v is not None:
            item = v.groups()
            value = seen.get(item)
            if value is None:
                a, t, u = item
                value = seen[item] = read_axis_value(a, None if t[0] == "*" else float(t), u, t)
            items.append(value)
            pos = v.end()
            v = _FAST_NEXT.match(text, pos)
        groups.append(read_position_group(int(n), None if uf == "F" else int(uf), None if ut == "F" else int(ut),
                                          config, tuple(items)))
        g = _FAST_GROUP.match(text, pos)
    end = _FAST_END.match(text, pos)
    if end is None or end.end() != len(text):
        return None
    index, comment = head.groups()
    return read_position_record(int(index), comment[1:] if comment else "", tuple(groups), row)


def _record_error(text: str, row: int, source: str) -> ParseError:
    """The error of a record the grammar refuses, at the line and column of the record as written where the
    grammar stops (the record's layout, which the grammar read first, has other columns)."""
    try:
        grammar().parse(text, start="pos_record")
    except UnexpectedInput as exc:
        line, col = getattr(exc, "line", 1) or 1, getattr(exc, "column", 1) or 1
        written = text.split("\n")[line - 1].replace("\t", " ")  # a column a character: the caret points right
        return ParseError(source, row + line - 1, col, "not a /POS record armtwin knows", written)
    return ParseError(source, row, 1, "not a /POS record armtwin knows", text.split("\n")[0])


def _positions(lines, start, stop, source) -> tuple[PositionRecord, ...]:
    block = "\n".join(lines[start:stop])
    out = []
    row, counted, seen = start + 1, 0, {}
    stray = None  # the first text between records: reported after the records, as a record's error comes first
    for m in _POS_RECORD.finditer(block):
        if stray is None and not block[counted:m.start()].isspace() and m.start() > counted:
            stray = counted
        row += block.count("\n", counted, m.start())
        counted = m.start()
        try:
            record = _fast_record(m.group(0), row, seen)
            out.append(record if record is not None else _record(m.group(0), row))
        except UnexpectedInput:
            raise _record_error(m.group(0), row, source) from None
        row += block.count("\n", counted, m.end())
        counted = m.end()
    if stray is None and block[counted:].strip():
        stray = counted
    if stray is not None:
        rest = block[stray:].lstrip()
        row = start + 1 + block.count("\n", 0, len(block) - len(rest))
        raise ParseError(source, row, 1, "text in /POS outside any P[...]{...}; record", rest.split("\n")[0][:80])
    return tuple(out)
