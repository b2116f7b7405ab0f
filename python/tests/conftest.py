"""Shared helpers: the command line's binary, for comparing the package with it."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DESCRIPTIONS = ROOT / "systems" / "descriptions"


def _binary():
    b = os.environ.get("UNDERACTUATED_BIN")
    if b:
        return b
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "underactuated"
        if p.is_file():
            return str(p)
    return None


@pytest.fixture(scope="session")
def cli():
    """Runs the command line (``$UNDERACTUATED_BIN``, else the workspace's
    ``target/{debug,release}/underactuated``) and returns its stdout; the tests that compare
    with it are skipped when there is none (``.ci/python`` sets the variable)."""
    b = _binary()
    if b is None:
        pytest.skip("no underactuated binary: set UNDERACTUATED_BIN or build it (cargo build)")

    def run(*args):
        out = subprocess.run([b, *args], capture_output=True, text=True, cwd=ROOT)
        assert out.returncode == 0, f"{args}: {out.stderr}"
        return out.stdout

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    return lambda *args: json.loads(cli(*args))


def close(a, b, at="", rel=1e-12):
    """Equal JSON, numbers within ``rel`` (relative): for the few outputs whose last bits
    differ between two processes (see docs/guide/python.md)."""
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None or isinstance(a, str):
        assert a == b, at
    elif isinstance(a, (int, float)):
        assert isinstance(b, (int, float)), at
        assert abs(a - b) <= rel * max(abs(a), abs(b), 1e-300), f"{at}: {a} != {b}"
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), at
        for i, (x, y) in enumerate(zip(a, b)):
            close(x, y, f"{at}[{i}]", rel)
    elif isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), f"{at}: {list(a)} != {list(b)}"
        for k in a:
            close(a[k], b[k], f"{at}.{k}", rel)
    else:
        assert a == b, at
