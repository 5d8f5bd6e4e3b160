"""TP parsing and checking speed over the whole corpus (shared/corpus/tp), against lark alone.

armtwin recognises the common statement shapes and /POS records with hand-written patterns (tp/fastpath.py:
patterns, and statement frames around expressions read by a small automaton; parse._fast_record; lark parses a
recognised line's tree only when it is used), parses every other shape once with lark, and reads each distinct
line once; every cache is cleared before each pass (parse.clear_caches, inside the timed pass). The baseline runs
lark's LALR parser of the same grammar on every instruction and record of the same files in the same run.
Target: at least 10 MB/s of parsing. Wall and CPU time are both reported (best of repeats): on a loaded machine
the CPU time and the ratio to lark alone are the numbers that do not depend on the load. The CPU time of the
process (`*_cpu_*`) counts any other thread of the process too; the CPU time of this thread
(`*_thread_cpu_*`) is the parse's own cost on one core.

Run: make bench, or python benchmarks/tp.py [--json] [--repeats N] [--corpus DIR].
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path

from common import best_cpu_time, best_time, print_table

from armtwin import load_robot
from armtwin.cell import load_cell
from armtwin.errors import ParseError
from armtwin.tp import parse_text
from armtwin.tp.check import check
from armtwin.tp.parse import clear_caches, grammar
from armtwin.cell.programs import cell_frames

DEFAULT_CORPUS = Path(os.environ.get("ARMTWIN_SHARED", Path(__file__).resolve().parents[2] / "shared")) / "corpus" / "tp"
_MN_LINE = re.compile(r"^\s*\d*\s*:(.*);", re.M)
_RECORD = re.compile(r"P\[[^\]]*\]\s*\{.*?\}\s*;", re.S)


def parse_all(texts):
    programs = []
    for text in texts:
        try:
            programs.append(parse_text(text))
        except ParseError:
            pass
    return programs


def lark_alone(texts):
    """The grammar on every instruction and /POS record, no caching (what a plain lark parser costs)."""
    parser = grammar()
    for text in texts:
        for content in _MN_LINE.findall(text):
            content = content.strip()
            if content and not content.startswith(("!", "//", "--")):
                try:
                    parser.parse(content, start="statement")
                except Exception:
                    pass
        for record in _RECORD.findall(text):
            try:
                parser.parse(record, start="pos_record")
            except Exception:
                pass


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS)
    args = parser.parse_args()
    files = sorted(args.corpus.glob("*/*.LS"))
    if not files:
        print(f"skipped: no .LS files under {args.corpus} (set ARMTWIN_SHARED or --corpus)", file=sys.stderr)
        return 0
    texts = [f.read_bytes().decode("latin-1") for f in files]
    size = sum(len(t.encode("latin-1")) for t in texts)
    cell = load_cell()
    robot = load_robot(cell.robot)
    frames = cell_frames(cell, robot)
    grammar()

    def cold_parse():
        clear_caches()
        return parse_all(texts)

    def cold_parse_and_check():
        for program in cold_parse():
            check(program, robot, frames)

    parse_s = best_time(cold_parse, args.repeats)
    check_s = best_time(cold_parse_and_check, args.repeats)
    lark_s = best_time(lambda: lark_alone(texts), max(1, args.repeats // 2))
    parse_cpu_s = best_cpu_time(cold_parse, args.repeats)
    lark_cpu_s = best_cpu_time(lambda: lark_alone(texts), max(1, args.repeats // 2))
    parse_thread_s = best_cpu_time(cold_parse, args.repeats, clock=time.thread_time)
    lark_thread_s = best_cpu_time(lambda: lark_alone(texts), max(1, args.repeats // 2), clock=time.thread_time)
    result = {"files": len(files), "bytes": size, "parse_mb_s": size / 1e6 / parse_s,
              "parse_and_check_mb_s": size / 1e6 / check_s, "lark_alone_mb_s": size / 1e6 / lark_s,
              "speedup_vs_lark_alone": lark_s / parse_s, "parse_cpu_mb_s": size / 1e6 / parse_cpu_s,
              "lark_alone_cpu_mb_s": size / 1e6 / lark_cpu_s, "speedup_vs_lark_alone_cpu": lark_cpu_s / parse_cpu_s,
              "parse_thread_cpu_mb_s": size / 1e6 / parse_thread_s,
              "lark_alone_thread_cpu_mb_s": size / 1e6 / lark_thread_s,
              "speedup_vs_lark_alone_thread_cpu": lark_thread_s / parse_thread_s}
    if args.json:
        print(json.dumps(result))
    else:
        print_table("armtwin TP parsing and checking over the corpus, cold caches, against lark alone (best of repeats)",
                    result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
