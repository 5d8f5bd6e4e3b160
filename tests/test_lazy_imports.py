"""Packages that export their names lazily (armtwin/lazy.py) read as eager ones did, and a TP check loads none
of the heavy modules it does not use."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

PRESS_CYCLE = Path(__file__).resolve().parents[1] / "src" / "armtwin" / "programs" / "PRESS_CYCLE.LS"


def run_python(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout.splitlines()[-1]


def test_a_name_loads_its_own_submodule_only():
    out = run_python("import sys\nfrom armtwin.trajectory import plan_program\nfrom armtwin.dynamics import build_dynamics\n"
                     "print(sorted(m for m in sys.modules if m.startswith(('armtwin.trajectory.', 'armtwin.dynamics.'))))")
    loaded = set(eval(out))
    assert "armtwin.trajectory.program" in loaded and "armtwin.dynamics.model" in loaded
    assert not loaded & {"armtwin.trajectory.topp", "armtwin.trajectory.jerk", "armtwin.dynamics.algorithms",
                         "armtwin.dynamics.compiled"}


def test_an_export_named_as_its_module_stays_the_function_after_the_module_loads():
    out = run_python("import armtwin.trajectory as t\nimport armtwin.trajectory.quintic, armtwin.trajectory.feasibility\n"
                     "from armtwin.trajectory import quintic, feasibility\n"
                     "print(callable(quintic), type(t.feasibility).__name__, sorted(set(t.__all__) - set(dir(t))))")
    assert out == "True function []"


def test_every_exported_name_resolves_and_an_unknown_one_is_an_attribute_error():
    out = run_python("import armtwin.dynamics as d, armtwin.trajectory as t\n"
                     "print(all(getattr(p, n) is not None for p in (d, t) for n in p.__all__), hasattr(d, 'nothing'))")
    assert out == "True False"


def test_a_tp_check_loads_neither_scipy_spatial_nor_the_compiled_dynamics_nor_simpy():
    code = ("import json, runpy, sys, atexit\n"
            "atexit.register(lambda: print(json.dumps(sorted(sys.modules))))\n"
            f"sys.argv = ['armtwin', 'tp', 'check', {str(PRESS_CYCLE)!r}]\n"
            "runpy.run_module('armtwin', run_name='__main__')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "0 error(s)" in done.stdout
    modules = set(json.loads(done.stdout.splitlines()[-1]))
    assert "armtwin.cell.verdicts" in modules and "coal" in modules  # the geometry check ran
    assert not modules & {"scipy.spatial", "armtwin.dynamics.compiled", "armtwin.trajectory.topp", "simpy",
                          "armtwin.model.urdf", "ruckig"}
