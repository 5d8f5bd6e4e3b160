"""FANUC TP programs: parse (grammar.lark), write, check and run .LS files."""

from armtwin.tp.ast import Instruction, PositionGroup, PositionRecord, Program
from armtwin.tp.parse import parse_file, parse_instruction, parse_text

__all__ = ["Instruction", "PositionGroup", "PositionRecord", "Program", "parse_file", "parse_instruction",
           "parse_text"]
