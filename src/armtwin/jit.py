"""numba compilation for armtwin: every kernel is cached on disk, and a first-run compilation is announced.

numba compiles a kernel at its first call and stores the machine code beside the source (or in the user's
cache folder when that is read-only); later processes load it in milliseconds. Compiling takes seconds, so
the first compilation in a process prints, once per package, what is being compiled and about how long it
takes. numba's "numba:compile" event fires only on a cache miss, so a warm start prints nothing.
"""

from __future__ import annotations

import sys

import numba
from numba.core import event

#: About how long (s, on a 2-core machine) compiling each package's kernels takes on the first run.
COMPILE_ESTIMATE_S = {"armtwin.kinematics": 10, "armtwin.dynamics": 60, "armtwin.control": 30, "armtwin.simulation": 30,
                      "armtwin.trajectory": 10}

#: The options of every armtwin kernel: machine code cached on disk, the GIL released, and numpy's error
#: model (x / 0 is inf, not ZeroDivisionError: the check would keep loops from being vectorised).
OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}
#: The decorator of every armtwin kernel.
njit = numba.njit(**OPTIONS)
#: The same for a kernel whose `numba.prange` loops run on numba's threads (numba.get_num_threads()).
njit_parallel = numba.njit(**OPTIONS, parallel=True)
#: For thin functions that open tuples of arrays: compiled into each caller (numba inlines them before typing).
inline = numba.njit(**OPTIONS, inline="always")
#: For hot loops that allocate no array: compiled without numba's reference counting (NRT), so the views and
#: tuple fields a tick takes cost nothing; with it, a count on every one was half the simulator's tick. Such a
#: function takes every array it needs as an argument and must not create or return one.
njit_noalloc = numba.njit(**OPTIONS, _nrt=False)


class CompileNotice(event.Listener):
    """Prints one line on stderr when the kernels of an armtwin package start compiling."""

    def __init__(self):
        self.announced: set[str] = set()

    def on_start(self, ev: event.Event) -> None:
        module = ev.data["dispatcher"].py_func.__module__
        package = ".".join(module.split(".")[:2])
        if package.split(".")[0] != "armtwin" or package in self.announced:
            return
        self.announced.add(package)
        estimate = COMPILE_ESTIMATE_S.get(package)
        about = f", about {estimate} s" if estimate else ""
        print(f"armtwin: compiling the {package} kernels for this machine (first run only{about}; "
              "later runs load them from the disk cache) ...", file=sys.stderr, flush=True)

    def on_end(self, ev: event.Event) -> None:
        """Nothing to report at the end: the command's own output follows."""


event.register("numba:compile", CompileNotice())
