"""Shared fixtures: the embedded robots, random joint samples and the ../shared reference data."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from armtwin import load_robot

SHARED = Path(os.environ.get("ARMTWIN_SHARED", Path(__file__).resolve().parents[2] / "shared"))


def shared_path(*parts: str) -> Path:
    """A file under ../shared, or a skip with the reason when the folder is absent."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"reference data not found at {path} (set ARMTWIN_SHARED to the shared/ folder)")
    return path


@pytest.fixture(scope="session")
def gripper(ic):
    """The thesis's gripper (UT 1)."""
    return ic.tool("gripper")


@pytest.fixture(scope="module")
def dyn(ic, gripper):
    """The iC with the gripper and a 5 kg charge at the TCP, a fresh one per module (a model is mutable:
    set_payload); a test module may define its own."""
    from armtwin.dynamics import Payload, build_dynamics

    return build_dynamics(ic, gripper, Payload(5.0, gripper.T_faceplate_tcp[:3, 3]))


@pytest.fixture(scope="session")
def ic():
    return load_robot("r2000ic_210f")


@pytest.fixture(scope="session")
def ib():
    return load_robot("r2000ib_210f")


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def random_joints(model, n: int, rng, margin: float = 0.0) -> np.ndarray:
    """n pendant joint vectors uniform in the box limits (shrunk by margin rad)."""
    return rng.uniform(model.limits.lower + margin, model.limits.upper - margin, size=(n, 6))


@pytest.fixture
def armtwin(capsys, monkeypatch):
    """Run `armtwin ARGS...` in this process through the entry point a shell calls: (exit code, stdout, stderr)."""
    from armtwin.cli.main import main

    def run(*args: str):
        monkeypatch.setattr("sys.argv", ["armtwin", *args])
        with pytest.raises(SystemExit) as stop:
            main()
        captured = capsys.readouterr()
        return stop.value.code, captured.out, captured.err

    return run
