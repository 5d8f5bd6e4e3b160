"""The production cell around the arm: named positions, the charge, the hot transfer (cell/model.py)."""

from armtwin.cell.model import Cell, TransferSpec, builtin_cells, load_cell

__all__ = ["Cell", "TransferSpec", "builtin_cells", "load_cell"]
