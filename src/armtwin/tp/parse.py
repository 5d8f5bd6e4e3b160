"""Read ASCII TP (.LS) as controllers write it: the line structure here, the syntax in grammar.lark.

The file is Latin-1 with CRLF or LF. Sections come in the order /PROG, /ATTR, /APPL, /MN, /POS, /END.
/MN lines are `N:` numbered (or `:` only, as generators and TP+ write them); a line that starts with `:` while
the previous instruction has no `;` yet continues it (the second point of a C move); lines numbered in a
wider field after a TB/DB … P-SPS or POINT_LOGIC motion belong to its point-logic block, closed by `------`.
Remarks (`!`), commented-out instructions (`//`) and blank lines are kept. Listings in another pendant
language than English are refused with a clear error.
"""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Tree
from lark.exceptions import LarkError, UnexpectedInput

from armtwin.errors import ParseError
from armtwin.tp.ast import (
    BLANK,
    COMMENTED,
    DASH_COMMENT,
    REMARK,
    Attribute,
    AxisValue,
    Instruction,
    PointLogicLine,
    PositionGroup,
    PositionRecord,
    Program,
)

SECTIONS = ("/PROG", "/ATTR", "/APPL", "/MN", "/POS", "/END")
_LINE = re.compile(r"^(\s*)(\d*)\s*:(.*)$")
_POS_RECORD = re.compile(r"P\[[^\]]*\]\s*\{.*?\}\s*;", re.S)
#: Words only a non-English pendant prints (German listings: tp-format.md §3).
_FOREIGN = re.compile(r"\b(WENN|WARTE|AUFRUF|BENUTZER_NUM|WKZ_NUM|TRAGLST|ZEIT VOR|WEG VOR|KOMMENTAR|ZEILEN|"
                      r"SCHUTZ|KONFIG|SPRUNG|MARKE)\b|\[&\]|=\(?(AN|AUS)\)?\s*;")
#: CALL/RUN with arguments the grammar does not type (vendor macros: CALL VW_USER(Basic1, ,EIN/AUS=ON)).
_RAW_CALL = re.compile(r"^(CALL|RUN)\s+([A-Za-z_][A-Za-z0-9_]*)\s*\((.*)\)$")


@lru_cache(maxsize=1)
def grammar() -> Lark:
    """The LALR parser of grammar.lark (statements and /POS records)."""
    text = (resources.files("armtwin") / "tp" / "grammar.lark").read_text(encoding="utf-8")
    return Lark(text, start=["statement", "pos_record"], parser="lalr", lexer="contextual",
                keep_all_tokens=True, propagate_positions=True, cache=False)


def canonical_text(tree: Tree, source: str) -> str:
    """The tokens of `tree` as written, with any white space between two tokens folded to one space."""
    tokens = [t for t in tree.scan_values(lambda v: isinstance(v, Token))] if isinstance(tree, Tree) else [tree]
    out, end = [], None
    for tok in tokens:
        if end is not None and tok.start_pos > end:
            out.append(" ")
        out.append(str(tok))
        end = tok.end_pos
    return "".join(out)


@lru_cache(maxsize=65536)
def _statement(content: str):
    """Parse one instruction (cached: programs repeat many lines); returns (kind, canonical text, tree)."""
    tree = grammar().parse(content, start="statement")
    kind = tree.data if isinstance(tree, Tree) else "empty"
    return str(kind), canonical_text(tree, content), tree


def parse_instruction(content: str, source: str = "<tp>", line: int = 0, col: int = 1) -> Instruction:
    """One instruction's text (between the line number's ':' and the ';')."""
    stripped = content.strip()
    offset = col + len(content) - len(content.lstrip())
    if not stripped:
        return Instruction(BLANK, "", line, offset)
    if stripped.startswith("!"):
        return Instruction(REMARK, stripped[1:], line, offset)
    if stripped.startswith("//"):
        return Instruction(COMMENTED, content.lstrip()[2:], line, offset)
    if stripped.startswith("--"):
        return Instruction(DASH_COMMENT, stripped[2:], line, offset)
    try:
        kind, text, tree = _statement(stripped)
    except UnexpectedInput as exc:
        raw = _RAW_CALL.match(stripped)
        if raw:
            return Instruction("call" if raw.group(1) == "CALL" else "run",
                               f"{raw.group(1)} {raw.group(2)}({raw.group(3)})", line, offset)
        column = getattr(exc, "column", 1) or 1
        found = getattr(exc, "token", None)
        what = f"unexpected '{found}'" if found is not None and str(found) else "unexpected end of instruction"
        raise ParseError(source, line, offset + column - 1, f"{what}: not a TP instruction armtwin knows",
                         stripped) from None
    except LarkError as exc:
        raise ParseError(source, line, offset, f"cannot parse: {exc}", stripped) from None
    at = None
    if kind == "motion_via":
        second = [c for c in tree.children if isinstance(c, Tree) and c.data in ("p_ref", "pr_ref")][1]
        first_token = next(second.scan_values(lambda v: isinstance(v, Token)))
        at = len(canonical_text(_prefix(tree, first_token), stripped)) + 1
    return Instruction(kind, text, line, offset, tree=tree, continuation_at=at)


def _prefix(tree: Tree, stop: Token) -> Tree:
    """The tokens of `tree` before `stop`, as a flat tree (to measure where a C move's second point starts)."""
    tokens = []
    for tok in tree.scan_values(lambda v: isinstance(v, Token)):
        if tok is stop:
            break
        tokens.append(tok)
    return Tree("prefix", tokens)


def parse_file(path: str | Path) -> Program:
    """Parse an .LS file (Latin-1, CRLF or LF)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ParseError(str(path), 0, 0, f"cannot read the file: {exc.strerror}") from None
    return parse_text(data.decode("latin-1"), str(path))


def parse_text(text: str, source: str = "<tp>") -> Program:
    """Parse the text of a TP program."""
    crlf = "\r\n" in text
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    starts = {}
    for i, line in enumerate(lines):
        head = line.strip().split(" ")[0].upper() if line.strip().startswith("/") else ""
        head = "/END" if head.startswith("/END") else head
        if head in SECTIONS and head not in starts:
            starts[head] = i
    if "/PROG" not in starts:
        raise ParseError(source, 1, 1, "not a TP program: no /PROG line (an .LS file can also be a listing or a log)",
                         lines[0][:80] if lines else "")
    if "/MN" not in starts:
        raise ParseError(source, starts["/PROG"] + 1, 1, "no /MN section")
    foreign = _FOREIGN.search("\n".join(lines[starts["/PROG"]:]))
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
                   source=source, crlf=crlf)


def _attributes(lines, start, stop, source) -> tuple[Attribute, ...]:
    out, pending, first = [], "", start
    for i in range(start, stop):
        line = lines[i].strip()
        if not line:
            continue
        if not pending:
            first = i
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
            out.append(Attribute("TCD", "", tuple(items)))
        else:
            key, sep, value = body.partition("=")
            if not sep:
                raise ParseError(source, first + 1, 1, "an /ATTR line needs KEY = value;", pending)
            out.append(Attribute(key.strip(), value.strip()))
        pending = ""
    if pending:
        raise ParseError(source, first + 1, 1, "an /ATTR entry is not closed with ';'", pending)
    return tuple(out)


def _main(lines, start, stop, source) -> tuple[Instruction, ...]:
    out: list[Instruction] = []
    pending = None  # (number, text, line, col) of an instruction still waiting for its ';'
    logic: list[PointLogicLine] | None = None
    for i in range(start, stop):
        raw = lines[i]
        if not raw.strip():
            continue
        if logic is not None and raw.strip().startswith("------"):
            out[-1] = _with_logic(out[-1], tuple(logic))
            logic = None
            continue
        m = _LINE.match(raw)
        if not m:
            raise ParseError(source, i + 1, 1, "an /MN line must start with 'N:' (or ':')", raw.strip())
        indent, number, body = m.groups()
        if logic is not None:
            if number and len(indent) + len(number) >= 6:
                logic.append(PointLogicLine(int(number), _body(body)[0].lstrip()))
                continue
            out[-1] = _with_logic(out[-1], tuple(logic))
            logic = None
        if pending is not None and not number:
            number0, text0, line0, col0 = pending
            text0 = f"{text0} {body.strip()}"
            pending = (number0, text0, line0, col0)
        else:
            if pending is not None:
                raise ParseError(source, pending[2], pending[3], "instruction not closed with ';'", pending[1].strip())
            pending = (int(number) if number else None, body, i + 1, len(indent) + len(number) + 2)
        number0, text0, line0, col0 = pending
        if ";" not in text0:
            continue
        content, trailing = _body(text0)
        ins = parse_instruction(content, source, line0, col0)
        ins = Instruction(ins.kind, ins.text, ins.line, ins.col, number0, ins.tree, ins.continuation_at, (),
                          trailing)
        out.append(ins)
        pending = None
        if ins.kind.startswith("motion") and re.search(r"P-SPS|POINT_LOGIC", ins.text):
            logic = []
    if pending is not None:
        raise ParseError(source, pending[2], pending[3], "instruction not closed with ';'", pending[1].strip())
    if logic is not None:
        out[-1] = _with_logic(out[-1], tuple(logic))
    return tuple(out)


def _body(text: str) -> tuple[str, str]:
    """Content before the instruction's ';' and what follows it. The ';' is the last one, unless text
    follows it that is itself a remark (`; ! note`)."""
    remark = re.search(r";\s*!", text)
    if remark:
        return text[:remark.start()], text[remark.start() + 1:].strip()
    cut = text.rfind(";")
    return text[:cut], text[cut + 1:].strip()


def _with_logic(ins: Instruction, logic) -> Instruction:
    return Instruction(ins.kind, ins.text, ins.line, ins.col, ins.number, ins.tree, ins.continuation_at, logic,
                       ins.trailing)


def _positions(lines, start, stop, source) -> tuple[PositionRecord, ...]:
    block = "\n".join(lines[start:stop])
    out = []
    offset = start
    for m in _POS_RECORD.finditer(block):
        row = offset + block[:m.start()].count("\n") + 1
        try:
            tree = grammar().parse(m.group(0), start="pos_record")
        except UnexpectedInput as exc:
            text = m.group(0).split("\n")[(getattr(exc, "line", 1) or 1) - 1].strip()
            raise ParseError(source, row + (getattr(exc, "line", 1) or 1) - 1, getattr(exc, "column", 1) or 1,
                             "not a /POS record armtwin knows", text) from None
        out.append(_record(tree, row))
    rest = _POS_RECORD.sub("", block).strip()
    if rest:
        row = offset + 1 + block[:block.find(rest[:20])].count("\n")
        raise ParseError(source, row, 1, "text in /POS outside any P[...]{...}; record", rest.split("\n")[0][:80])
    return tuple(out)


def _record(tree: Tree, row: int) -> PositionRecord:
    tokens = [c for c in tree.children if isinstance(c, Token)]
    index = int(next(t for t in tokens if t.type == "INT"))
    comment = next((str(t)[1:] for t in tokens if t.type == "POS_COMMENT"), "")
    groups = []
    for g in (c for c in tree.children if isinstance(c, Tree) and c.data == "pos_group"):
        label = next(t for t in g.children if isinstance(t, Token) and t.type == "GROUP")
        frames = {}
        config = None
        values = []
        for part in g.children:
            if not isinstance(part, Tree):
                continue
            if part.data == "frame_field":
                name, value = str(part.children[0]), str(part.children[2])
                frames[name] = None if value == "F" else int(value)
            elif part.data == "config_field":
                config = str(part.children[2])[1:-1]
            elif part.data == "pos_values":
                for v in (c for c in part.children if isinstance(c, Tree)):
                    name, number, unit = str(v.children[0]), str(v.children[2]), str(v.children[3])
                    values.append(AxisValue(name, None if number.startswith("*") else float(number), unit, number))
        groups.append(PositionGroup(int(str(label)[2:-1]), frames.get("UF"), frames.get("UT"), config, tuple(values)))
    return PositionRecord(index, comment, tuple(groups), row)
