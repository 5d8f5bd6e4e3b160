"""Write a Program as a controller writes it: numbered /MN lines, tab-aligned /ATTR, %.3f /POS values.

Layout of real exports (tp-format.md §1–4): line numbers right-aligned in 4 columns; motion right after the
colon and closed by four spaces and ';', anything else after two spaces and closed by ' ;'; a C move's second
point on a continuation line `    :  `; point-logic lines in a 7-column field, closed by `------`. /ATTR keys are
padded with tabs to column 16 (TCD items to column 24). /POS values are 10 wide with 3 decimals, the leading
zero dropped (`.500`, `-.000`), ` mm` after two spaces and `deg` after one, fields separated by tabs.
"""

from __future__ import annotations

import re

from armtwin.tp.ast import BLANK, COMMENTED, DASH_COMMENT, REMARK, AxisValue, Instruction, PositionRecord, Program


def _tabs(text: str, column: int) -> str:
    """`text` followed by tabs (8-column stops) up to at least `column`."""
    width = len(text)
    tabs = 1
    while (width // 8 + tabs) * 8 < column:
        tabs += 1
    return text + "\t" * tabs


def _number(value: float | None) -> str:
    if value is None:
        return "********"
    digits = 3 if abs(value - round(value, 3)) < 1e-9 else 6  # generators write 6 decimals; keep them
    text = f"{value:.{digits}f}"
    if text.startswith("0."):
        text = text[1:]
    elif text.startswith("-0."):
        text = "-" + text[2:]
    return text.rjust(10) if len(text) < 10 else " " + text


def _axis(v: AxisValue) -> str:
    label = f"{v.name}=" if v.name[0] in "JE" else f"{v.name} ="  # J1=, E1=; X =, RX =
    if v.name[0] == "E" and v.value is None:
        label = f"{v.name} ="  # an untaught extended axis prints as `E1 = ********  mm`
    if v.value is None:
        value = f" {v.text}" if v.text else " ********"
    elif v.text and float(v.text) == v.value:
        decimals = len(v.text.partition(".")[2])
        width = 7 + decimals if decimals > 3 else 10  # generators' 6 decimals get a 13-wide field
        value = v.text.rjust(width) if len(v.text) < width else " " + v.text
    else:
        value = _number(v.value)
    return f"{label}{value}{'  mm' if v.unit == 'mm' else ' deg'}"


def write_position(record: PositionRecord) -> list[str]:
    """The lines of one P[] record."""
    out = [f"P[{record.index}{':' + record.comment if record.comment else ''}]{{"]
    for g in record.groups:
        out.append(f"   GP{g.group}:")
        uf = "F" if g.uf is None else str(g.uf)
        ut = "F" if g.ut is None else str(g.ut)
        frame = f"\tUF : {uf}, UT : {ut},"
        out.append(frame + (f"\t\tCONFIG : '{g.config}'," if g.config is not None else "\t"))
        items = [_axis(v) for v in g.values]
        for k in range(0, len(items), 3):
            chunk = ",\t".join(items[k:k + 3])
            follows = g.values[k + 3] if k + 3 < len(items) else None
            # untaught extended axes follow the last WPR value without a ','
            comma = follows is not None and not (follows.name[0] == "E" and follows.value is None and g.cartesian)
            out.append("\t" + chunk + ("," if comma else ""))
    out.append("};")
    return out


#: TB/TA/DB/DA times and distances, printed right-aligned in 7 columns (`TB    .10sec`).
_TIMED = re.compile(r"\b(TB|TA|DB|DA) (-?[\d.]+)(sec|mm)\b")
#: Instructions a controller closes with four spaces before the ';', as it does motion (a CALL with
#: arguments is closed with one); the spacing as written is kept when the instruction was parsed.
LONG_END_KINDS = ("call", "wait_condition", "condition_stmt", "assignment", "string_assignment", "generic", "vision")
LONG_END = "    ;"
#: SELECT's case lines are indented to line up under the SELECT's value.
CASE_INDENT = " " * 9


def write_instruction(ins: Instruction, number: int | None, unnumbered: tuple[str, str] = ("    :", "  ")) -> list[str]:
    """The /MN lines of one instruction numbered `number` (None: an unnumbered upload listing, written with
    its prefix and the gap after the ':', `    :  R[1]=1 ;` or TP+'s ` : R[1]=1 ;`)."""
    gap = "  " if number is not None else unnumbered[1]
    head = f"{number:>4}:" if number is not None else unnumbered[0]
    motion_head = head + (" " if gap == " " else "")
    if ins.kind == BLANK:
        lines = [f"{head}{gap} ;"]
    elif ins.kind in (REMARK, COMMENTED, DASH_COMMENT):
        mark = {REMARK: "!", COMMENTED: "//", DASH_COMMENT: "--"}[ins.kind]
        lines = [f"{head}{gap}{mark}{ins.text}{';' if ins.text.endswith(' ') or ins.close == '' else ' ;'}"]
    elif ins.kind in ("select_case", "select_else"):
        lines = [f"{head}{CASE_INDENT}{ins.text}{(ins.close if ins.close is not None else ' ')};"]
    elif ins.kind.startswith("motion"):
        text = _TIMED.sub(lambda m: f"{m.group(1)}{m.group(2):>7}{m.group(3)}", ins.text)
        if ins.continuation_at is not None:
            cut = ins.continuation_at + len(text) - len(ins.text)
            first = ins.continued if ins.continued is not None else "    " if ins.kind == "motion_via" else ""
            lines = [f"{motion_head}{text[:cut - 1]}{first}",
                     f"    :  {text[cut:]}{ins.close if ins.close is not None else '    '};"]
        else:
            lines = [f"{motion_head}{text}{ins.close if ins.close is not None else '    '};"]
    elif ins.kind == "wait_time":
        number = ins.text[len("WAIT"):-len("(sec)")].strip()
        lines = [f"{head}{gap}WAIT{number:>7}(sec) ;"]
    elif ins.close is not None:
        lines = [f"{head}{gap}{ins.text}{ins.close};"]
    else:
        long_end = ins.kind in LONG_END_KINDS and not (ins.kind == "call" and ins.text.endswith(")"))
        lines = [f"{head}{gap}{ins.text}{LONG_END if long_end else ' ;'}"]
    if ins.trailing:
        lines[-1] += f" {ins.trailing}"
    if ins.logic:
        lines += [f"{p.number:>7}:  {p.text}{';' if p.text.endswith(' ') else ' ;'}" for p in ins.logic]
        lines.append("       ------ ;")
    return lines


def write(program: Program) -> str:
    """The program as .LS text (CRLF, as controllers write it, unless the source used LF)."""
    header = program.header.split()
    if header[1:] == [program.name, *([program.subtype] if program.subtype else [])]:
        out = [program.header]
    else:
        out = [f"/PROG  {program.name}" + (f"\t{program.subtype}" if program.subtype else "")]
    count = str(len(program.instructions))
    renumbered = any(ins.number != k for k, ins in enumerate(program.instructions, start=1))
    if program.attributes:
        out.append("/ATTR")
        for a in program.attributes:
            if a.key == "LINE_COUNT" and a.value != count and (renumbered or not a.text):  # as the controller recounts
                out.append(_tabs(a.key, 16) + f"= {count};")
            elif a.text:
                out += a.text.split("\n")
            elif a.key == "TCD":
                items = [_tabs(f"{'TCD:  ' if k == 0 else '      '}{name}", 24) + f"= {value}"
                         for k, (name, value) in enumerate(a.items)]
                out += [item + ("," if k + 1 < len(items) else ";") for k, item in enumerate(items)]
            else:
                out.append(_tabs(a.key, 16) + f"= {a.value};")
    if program.appl is not None:
        out.append("/APPL")
        out += list(program.appl)
    out.append("/MN")
    for k, ins in enumerate(program.instructions, start=1):
        if program.unnumbered is not None:
            out += write_instruction(ins, None, program.unnumbered)
        else:
            out += write_instruction(ins, k)
    if program.has_pos:
        out.append("/POS")
        for record in program.positions:
            out += write_position(record)
    out.append("/END")
    newline = "\r\n" if program.crlf else "\n"
    return newline.join(out) + newline
