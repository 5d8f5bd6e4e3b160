"""Reading the lark trees of grammar.lark: what the checker and the virtual controller both need."""

from __future__ import annotations

from lark import Token, Tree


def tokens(node) -> list[Token]:
    """Every token under `node` in source order (a token is its own list)."""
    return list(node.scan_values(lambda v: isinstance(v, Token))) if isinstance(node, Tree) else [node]


def child(node: Tree, name: str) -> Tree | None:
    """The first direct subtree named `name`, or None."""
    return next((c for c in node.children if isinstance(c, Tree) and c.data == name), None)


def token_of_type(node, type_: str) -> Token:
    """The first token of a terminal type under `node`."""
    return next(t for t in tokens(node) if t.type == type_)


def constant_index(node: Tree) -> int | None:
    """The literal index of a P[n]/LBL[n]-like node, or None when it is indirect (R[...])."""
    index = child(node, "index")
    if index is None:
        return None
    first = index.children[0]
    return int(first) if isinstance(first, Token) and first.type == "INT" else None
