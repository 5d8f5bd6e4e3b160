"""The statement shapes most programs are made of, recognised without the grammar (its parse deferred).

A shape is an instruction with its numbers replaced by 0, its strings by '' and its comments by ':'
(tp/parse.py). `kind_of(shape)` returns the grammar.lark rule of a shape that one of the patterns below
matches, or that `framed_kind` reads as a statement frame (IF, WAIT, FOR, an assignment) around expressions
checked by `is_expression`, else None: then lark parses the shape as before. Each pattern accepts a subset of what the grammar
accepts (tests/test_tp_parse_speed.py checks every match against lark), so a recognised line is a valid
statement; its tree is parsed from the grammar only when the checker or the virtual controller asks for it.
"""

from __future__ import annotations

import re

#: An index: a constant or an R[] (with an optional comment).
_IX = r"\[(?:0|R\[0:?\]|AR\[0\])(?::)?\]"
_PORT = r"(?:DI|DO|RI|RO|UI|UO|SI|SO|GI|GO|AI|AO|F|M)"
_REG = rf"(?:R{_IX}|PR\[0,0:?\]|{_PORT}{_IX}|AR\[0\])"
_VALUE = rf"(?:0|\(-0\)|{_REG})"
_NAME = r"(?!(?:END|ELSE|ENDIF|ENDFOR|ABORT|PAUSE|JMP|LBL|CALL|RUN|IF|WAIT|SELECT|FOR|ON|OFF|AND|OR|TO|DOWNTO|THEN)\b)[A-Z_][A-Z0-9_]*"
_TERM = rf"(?:(?:{_PORT}|R|AR){_IX}(?:=|<>|<|>|<=|>=)(?:ON|OFF|{_VALUE})|!?{_PORT}{_IX}|R{_IX})"
_TERMS = rf"{_TERM}(?: (?:AND|OR) {_TERM})*"
_CONDITION = rf"(?:{_TERMS}|\({_TERMS}\))"
_ARGS = rf"\((?:{_VALUE}|'')(?:,(?:{_VALUE}|''))*\)"
_CALL = rf"CALL {_NAME}(?:{_ARGS})?"
_OPTION = (rf"(?:ACC\d+|PTH|COORD|RTCP|Wjnt|INC|(?:Offset|Tool_Offset),PR{_IX}|Offset|Tool_Offset|"
           rf"(?:TB|TA) (?:0|R{_IX})(?:sec|msec),(?:P-SPS|POINT_LOGIC|{_PORT}{_IX}=(?:ON|OFF|PULSE(?:,0sec)?|0)|{_CALL})|"
           rf"(?:DB|DA) 0mm,(?:P-SPS|POINT_LOGIC|{_CALL})|(?:Skip|SkipJump),LBL{_IX}(?:,PR{_IX}=(?:LPOS|JPOS))?|"
           rf"ACC R{_IX}|VOFFSET(?:,VR{_IX})?)")
_MOTION = re.compile(rf"[JL] (?:P|PR){_IX} (?:(?:0|R{_IX})(?:%|mm/sec|cm/min|inch/min|deg/sec|sec|msec)|max_speed) "
                     rf"(?:FINE|CNT\d+|CNT R{_IX}|C[DR]\d+)(?: {_OPTION})*")
_MOTION_VIA = re.compile(rf"C (?:P|PR){_IX}(?: {_OPTION})* (?:P|PR){_IX} (?:0|R{_IX})(?:%|mm/sec|cm/min|inch/min|deg/sec|sec|msec) "
                         rf"(?:FINE|CNT\d+|CNT R{_IX})(?: {_OPTION})*")
_BRANCH = rf"(?:JMP LBL{_IX}|{_CALL})"

PATTERNS = (
    ("motion", _MOTION),
    ("motion_via", _MOTION_VIA),
    ("assignment", re.compile(rf"(?:R{_IX}|PR{_IX}|PR\[0,0:?\])=(?:{_VALUE}(?:[+\-*/]{_VALUE})?|LPOS|JPOS|"
                              rf"P{_IX}|PR{_IX}|\({_VALUE}[+\-*/]{_VALUE}\)|(?:TIMER|TIMER_OVERFLOW){_IX}|{_VALUE} (?:DIV|MOD) {_VALUE})")),
    ("io_set", re.compile(rf"{_PORT}{_IX}=(?:ON|OFF|PULSE|PULSE,0sec|{_VALUE}|\(!?{_PORT}{_IX}\)|\((?:ON|OFF)\))")),
    ("wait_time", re.compile(r"WAIT 0\(sec\)")),
    ("wait_condition", re.compile(rf"WAIT {_CONDITION}(?: TIMEOUT,LBL{_IX})?")),
    ("label", re.compile(rf"LBL{_IX}")),
    ("for_stmt", re.compile(rf"FOR R{_IX}={_VALUE} (?:TO|DOWNTO) {_VALUE}")),
    ("jump", re.compile(rf"JMP LBL{_IX}")),
    ("if_stmt", re.compile(rf"IF {_CONDITION},{_BRANCH}")),
    ("if_then", re.compile(rf"IF {_CONDITION} THEN")),
    ("select_stmt", re.compile(rf"SELECT R{_IX}={_VALUE},{_BRANCH}")),
    ("select_case", re.compile(rf"={_VALUE},{_BRANCH}")),
    ("select_else", re.compile(rf"ELSE,{_BRANCH}")),
    ("call", re.compile(rf"{_CALL}|CALL SR{_IX}")),
    ("run", re.compile(rf"RUN {_NAME}(?:{_ARGS})?|RUN SR{_IX}")),
    ("frame_select", re.compile(rf"(?:UFRAME_NUM|UTOOL_NUM)=(?:0|R{_IX}|AR{_IX})")),
    ("frame_set", re.compile(rf"(?:UFRAME|UTOOL){_IX}=PR{_IX}")),
    ("prog_setting", re.compile(rf"(?:ERROR_PROG|RESUME_PROG(?:\[0\])?)=(?:{_NAME}|SR{_IX})")),
    ("payload", re.compile(rf"PAYLOAD{_IX}")),
    ("override", re.compile(rf"OVERRIDE=(?:0%|R{_IX}|AR{_IX})")),
    ("timer", re.compile(rf"TIMER{_IX}=(?:START|STOP|RESET)")),
    ("ualm", re.compile(r"UALM\[(?:0|R\[0\])\]")),
    ("rsr", re.compile(r"RSR\[0\]=(?:ENABLE|DISABLE)")),
    ("monitor", re.compile(rf"MONITOR (?:END )?{_NAME}")),
    ("message", re.compile(r"MESSAGE\[\]")),
    ("end_stmt", re.compile(r"END")),
    ("abort_stmt", re.compile(r"ABORT")),
    ("pause_stmt", re.compile(r"PAUSE")),
    ("else_stmt", re.compile(r"ELSE")),
    ("endif_stmt", re.compile(r"ENDIF")),
    ("endfor_stmt", re.compile(r"ENDFOR")),
    ("condition_stmt", re.compile(rf"SKIP CONDITION {_CONDITION}")),
    ("lock_stmt", re.compile(r"(?:LOCK|UNLOCK) (?:PREG|VREG)")),
)


#: ---- the rarer shapes: a statement frame around expressions, each expression read by a tokenizer and a
#: small automaton (paren depth, what may follow what) instead of one nested regular expression ----------
_INDEX = r"(?:0|R\[0:?\]|AR\[0\])"
_SYSVAR = r"\$[A-Za-z_][A-Za-z0-9_]*(?:\[0\])?(?:\.\$[A-Za-z_][A-Za-z0-9_]*(?:\[0\])?)*"
_ATOM = (rf"(?:(?:R|SR|AR|VR|TIMER|TIMER_OVERFLOW){_IX}|PR\[{_INDEX},{_INDEX}:?\]|(?:P|PR){_IX}|{_PORT}{_IX}|{_SYSVAR}|"
         r"(?:ON|OFF)(?![+\-])|LPOS|JPOS|ERR_NUM|0|\(-0\)|'')")
#: One token of an expression; the word operators stand between single spaces, nothing else has any.
_TOKEN = re.compile(rf"(?P<atom>{_ATOM})|(?P<op>[+\-*/]| DIV | MOD )|(?P<cmp><>|<=|>=|=|<|>)|(?P<open>\()|"
                    r"(?P<close>\))|(?P<not>!)|(?P<join> AND | OR )")


def is_expression(text: str, logic: bool) -> bool:
    """Whether `text` is an `expr` of grammar.lark (`logic`: a `logic`, with !, comparisons, AND and OR)
    built of the atoms above: operands and operators alternate, '(' opens a logic, one comparison an operand."""
    depth, pos, operand, compared, last = 0, 0, False, [False], "join"
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            return False
        kind, pos = m.lastgroup, m.end()
        in_logic = logic or depth > 0
        if kind == "atom" and not operand:
            operand = True
        elif kind == "open" and not operand:
            depth += 1
            compared.append(False)
        elif kind == "not" and in_logic and last in ("join", "open", "not"):  # '!' starts a negation only
            pass
        elif kind == "op" and operand:
            operand = False
        elif kind == "cmp" and operand and in_logic and not compared[-1]:
            operand, compared[-1] = False, True
        elif kind == "join" and operand and in_logic:
            operand, compared[-1] = False, False
        elif kind == "close" and operand and depth > 0:
            depth -= 1
            compared.pop()
        else:
            return False
        last = kind
    return operand and depth == 0


_TARGET = re.compile(rf"(?:(?:R|SR){_IX}|PR{_IX}|PR\[{_INDEX},{_INDEX}:?\]|{_SYSVAR})=")
_IO_TARGET = re.compile(rf"{_PORT}{_IX}=")
_IO_PULSE = re.compile(rf"{_PORT}{_IX}=PULSE(?:,0sec)?")
_JUMP_OR_CALL = re.compile(_BRANCH)
_TIMEOUT = re.compile(rf" TIMEOUT,LBL{_IX}$")
_FOR = re.compile(rf"FOR R{_IX}=")
_CONDITION_WORD = re.compile(r"(?:SKIP|OFFSET|TOOL_OFFSET|VOFFSET) CONDITION ")


def _assignment_kind(text: str) -> str | None:
    """assignment or io_set of a target and an expression, else None."""
    for kind, target in (("assignment", _TARGET), ("io_set", _IO_TARGET)):
        m = target.match(text)
        if m is not None and is_expression(text[m.end():], logic=False):
            return kind
    return None


def _top_level_comma(text: str) -> int:
    """Where the first ',' outside brackets and parentheses is, or -1."""
    depth = 0
    for i, c in enumerate(text):
        if c in "[(":
            depth += 1
        elif c in "])":
            depth -= 1
        elif c == "," and depth == 0:
            return i
    return -1


def framed_kind(shape: str) -> str | None:
    """The kind of a statement frame around expressions: IF logic,branch / IF logic THEN / WAIT logic /
    target=expr / FOR R[i]=expr TO expr / SKIP CONDITION logic; None for anything else."""
    if shape.startswith("IF "):
        if shape.endswith(" THEN"):
            return "if_then" if is_expression(shape[3:-5], logic=True) else None
        cut = _top_level_comma(shape)
        if cut < 0 or not is_expression(shape[3:cut], logic=True):
            return None
        branch = shape[cut + 1:]
        known = _JUMP_OR_CALL.fullmatch(branch) or _IO_PULSE.fullmatch(branch) or _assignment_kind(branch)
        return "if_stmt" if known else None
    if shape.startswith("WAIT "):
        timeout = _TIMEOUT.search(shape)
        return "wait_condition" if is_expression(shape[5:timeout.start() if timeout else None], logic=True) else None
    if shape.startswith("FOR "):
        m = _FOR.match(shape)
        if m is None:
            return None
        parts = shape[m.end():].split(" TO " if " TO " in shape else " DOWNTO ")
        return "for_stmt" if len(parts) == 2 and all(is_expression(p, logic=False) for p in parts) else None
    m = _CONDITION_WORD.match(shape)
    if m is not None:
        return "condition_stmt" if is_expression(shape[m.end():], logic=True) else None
    return _assignment_kind(shape)


#: Every pattern as one alternative of one expression, tried in the order above (one call into the regular
#: expression engine per shape instead of one per pattern); the group that matched names the kind.
_ANY = re.compile("|".join(f"(?P<{kind}>{pattern.pattern})" for kind, pattern in PATTERNS))


def kind_of(shape: str) -> str | None:
    """The grammar rule of a statement shape the patterns or the frames recognise, or None (then the
    grammar decides)."""
    m = _ANY.fullmatch(shape)
    return m.lastgroup if m is not None else framed_kind(shape)
