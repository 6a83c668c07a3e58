"""Verdicts: Python gives the same verdict list as `armlock analyze --json` (the one judge)."""

import json
import math
import os
import subprocess
from pathlib import Path

import armlock

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "designs" / "requirements" / "grace-fo-paper.toml"


def cli_json(*args):
    """`armlock analyze ... --json`: (exit code, the document)."""
    exe = os.environ.get("ARMLOCK_BIN") or str(REPO / "target" / "release" / "armlock")
    p = subprocess.run([exe, "analyze", "--json", *map(str, args)], capture_output=True, text=True)
    return p.returncode, json.loads(p.stdout)


def same(a, b):
    """Verdict lists equal, NaN (None) included."""
    assert [v["name"] for v in a] == [v["name"] for v in b]
    for x, y in zip(a, b):
        assert x.keys() == y.keys(), (x, y)
        for k in x:
            if isinstance(x[k], float) and math.isnan(x[k]):
                assert math.isnan(y[k]), (k, x, y)
            else:
                assert x[k] == y[k], (k, x, y)


def test_grace_fo_against_the_paper_is_the_cli_verdict_list(tmp_path):
    code, doc = cli_json("--requirements", PAPER, "--out", tmp_path / "a")
    assert code == 3  # a requirement failed
    py = armlock.judge("grace-fo", PAPER)
    same(py, doc["requirements"])
    a = armlock.analyze("grace-fo", requirements=PAPER)
    same(a.requirements, doc["requirements"])
    assert a.to_dict() == doc
    # Nothing skipped: as many verdicts as the file states, each judged.
    assert len(py) == 9 and all(isinstance(v["pass"], bool) for v in py)


def test_lisa_mdal_is_the_cli_verdict_list(tmp_path):
    code, doc = cli_json("--design", "lisa-mdal", "--out", tmp_path / "l")
    assert code == 3
    py = armlock.judge("lisa-mdal")
    same(py, doc["requirements"])
    tdi = next(v for v in py if v["name"] == "tdi-capability")
    assert tdi["pass"] is False and 0.9 < tdi["f"] < 1.0 and tdi["margin"] < 1.0


def test_no_requirements_no_verdicts():
    assert armlock.analyze("grace-fo", doppler=False).requirements == []
