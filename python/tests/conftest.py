"""Shared fixtures: the CLI binary the binding is compared with, and small helpers."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """A function running the `armlock` binary (ARMLOCK_BIN, else target/release/armlock,
    built if missing) with arguments; returns its stdout."""
    exe = os.environ.get("ARMLOCK_BIN") or str(REPO / "target" / "release" / "armlock")
    if not os.path.exists(exe):
        subprocess.run(["cargo", "build", "--release", "--bin", "armlock"], cwd=REPO, check=True)

    def run(*args):
        p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        assert p.returncode == 0, f"armlock {' '.join(map(str, args))}: {p.stderr}"
        return p.stdout

    return run


def load_npz(path):
    """Every array of a run.npz, as numpy reads it."""
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def load_json(path):
    with open(path) as f:
        return json.load(f)
