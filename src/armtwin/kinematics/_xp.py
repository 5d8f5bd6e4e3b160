"""Two array namespaces for code written once for both Python floats and numpy arrays.

The scalar namespace (plain `math`) serves single calls, where numpy's per-call overhead (about 1 µs a
ufunc) would dominate; the vector namespace serves batches.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

SCALAR = SimpleNamespace(
    sqrt=math.sqrt, atan2=math.atan2, asin=math.asin, sin=math.sin, cos=math.cos, ceil=math.ceil,
    maximum=max, minimum=min, where=lambda cond, a, b: a if cond else b, any=bool, copysign=math.copysign,
)

VECTOR = SimpleNamespace(
    sqrt=np.sqrt, atan2=np.arctan2, asin=np.arcsin, sin=np.sin, cos=np.cos, ceil=np.ceil,
    maximum=np.maximum, minimum=np.minimum, where=np.where, any=np.any, copysign=np.copysign,
)
