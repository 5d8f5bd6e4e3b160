"""armtwin: model, plan, simulate, program and digitally twin a FANUC R-2000i/210F in a hot-press cell."""

from armtwin.model import load_robot

__version__ = "0.1.0"
__all__ = ["load_robot", "__version__"]
