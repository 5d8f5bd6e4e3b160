"""The I/O script: how the cell answers the robot's outputs (docs/tp.md, "I/O script").

A TOML file with the initial input states and rules "when DO[106] goes ON, set DI[100] OFF 2 s later":

    [initial]
    "DI[100]" = "OFF"

    [[rule]]
    when = "DO[101]=ON"
    then = "DI[100]=ON"
    after_s = 0.1
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from armtwin.errors import InputError

_PORT = re.compile(r"^\s*([A-Z]+)\[(\d+)\]\s*$")
_SIGNAL = re.compile(r"^\s*([A-Z]+\[\d+\])\s*=\s*(ON|OFF|-?\d+(?:\.\d+)?)\s*$")
#: The ports a rule may name (tp-format.md §3, I/O).
PORTS = ("DI", "DO", "RI", "RO", "UI", "UO", "SI", "SO", "GI", "GO", "AI", "AO", "WI", "WO", "F", "M")


def parse_port(text: str, where: str) -> tuple[str, int]:
    """The port and number of a signal written like DI[100]; InputError naming `where` otherwise."""
    m = _PORT.match(text) if isinstance(text, str) else None
    if not m:
        raise InputError(f"{where}: {text!r} is not a signal like DI[100] or GI[3]")
    port, index = m.groups()
    if port not in PORTS:
        raise InputError(f"{where}: {port} is not an I/O port ({', '.join(PORTS)})")
    if int(index) < 1:
        raise InputError(f"{where}: {port}[{index}]: I/O numbers start at 1")
    return port, int(index)


def parse_signal(text: str, where: str) -> tuple[str, int, float]:
    """The port, number and value of an assignment like DI[100]=ON or GI[3]=7 (ON 1.0, OFF 0.0)."""
    m = _SIGNAL.match(text)
    if not m:
        raise InputError(f"{where}: {text!r} is not a signal assignment like DI[100]=ON or GI[3]=7")
    port_text, value = m.groups()
    port, index = parse_port(port_text, where)
    return port, index, 1.0 if value == "ON" else 0.0 if value == "OFF" else float(value)


@dataclass(frozen=True)
class IORule:
    """When `when` becomes true, `then` is set `after` seconds later."""

    when: tuple[str, int, float]
    then: tuple[str, int, float]
    after: float


@dataclass(frozen=True)
class IOScript:
    """Initial input states and the rules by which the cell answers the robot's outputs."""

    initial: dict[tuple[str, int], float] = field(default_factory=dict)
    rules: tuple[IORule, ...] = ()

    @classmethod
    def load(cls, path: str | Path) -> "IOScript":
        """Read an I/O script file; a bad entry raises InputError naming the file, the entry and what was expected."""
        script = read_script(path)
        return cls(script.initial, tuple(IORule(r.when, r.then, r.after_s) for r in script.rules))


@dataclass(frozen=True)
class ScriptRule:
    """One [[rule]] as written: its signals, its delay (s), and the station activity it stands for (cell files'
    Gantt bars; None in a plain script)."""

    when: tuple[str, int, float]
    then: tuple[str, int, float]
    after_s: float
    station: str | None = None
    activity: str | None = None


@dataclass(frozen=True)
class Script:
    """An I/O script file's tables, checked: [initial] states, [[rule]]s and the [signals] names (raw; the
    cell's reader knows which names exist)."""

    initial: dict[tuple[str, int], float]
    rules: tuple[ScriptRule, ...]
    signals: dict
    source: str


def read_script(path: str | Path) -> Script:
    """The tables of the I/O script at `path`; a bad entry raises InputError naming the file, the entry and what
    was expected."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise InputError(f"{path}: cannot read the I/O script: {exc}") from None
    unknown = set(data) - {"initial", "rule", "signals"}
    if unknown:
        raise InputError(f"{path}: unknown table(s) {', '.join(sorted(unknown))}; an I/O script has [initial], "
                         "[[rule]] and [signals] (the cell's named signals, read by armtwin.cell.cycle)")
    initial = {}
    for key, value in data.get("initial", {}).items():
        port, index, v = parse_signal(f"{key}={value}", f"{path}: initial")
        initial[port, index] = v
    rules = []
    for k, rule in enumerate(data.get("rule", [])):
        where = f"{path}: rule {k + 1}"
        if not isinstance(rule, dict) or "when" not in rule or "then" not in rule:
            raise InputError(f"{where}: needs 'when' and 'then'")
        if ("station" in rule) != ("activity" in rule):
            raise InputError(f"{where}: a station rule needs both 'station' and 'activity'")
        after = rule.get("after_s", 0.0)
        if isinstance(after, bool) or not isinstance(after, (int, float)) or after < 0:
            raise InputError(f"{where}: after_s must be a number of seconds >= 0")
        rules.append(ScriptRule(parse_signal(str(rule["when"]), where), parse_signal(str(rule["then"]), where), float(after),
                                rule.get("station"), rule.get("activity")))
    signals = data.get("signals", {})
    if not isinstance(signals, dict):
        raise InputError(f"{path}: signals must be a table of names = \"PORT[n]\"")
    return Script(initial, tuple(rules), signals, str(path))
