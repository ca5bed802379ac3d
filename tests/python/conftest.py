"""Shared fixtures of the Python tests: the built nbv executable (NBV_BINARY, set by ctest), the
data folder (NBV_DATA_DIR) and helpers that run it. Run by ctest (label python) with PYTHONPATH
set to the build tree's python/ folder; by hand:
  PYTHONPATH=build/python NBV_BINARY=build/bin/nbv NBV_DATA_DIR=data python3 -m pytest tests/python
"""
import json
import os
import subprocess
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parent.parent


def _binary():
    path = os.environ.get("NBV_BINARY")
    if not path:
        raise RuntimeError("NBV_BINARY is not set: the path of the built nbv executable")
    return path


@pytest.fixture(scope="session")
def nbv_binary():
    return _binary()


@pytest.fixture(scope="session")
def data_dir():
    return Path(os.environ.get("NBV_DATA_DIR", SOURCE / "data"))


@pytest.fixture(scope="session")
def default_scene(data_dir):
    return str(data_dir / "scenes" / "default.yaml")


def run_nbv(*args, check=True):
    """Runs `nbv ARGS...`; returns the CompletedProcess (text)."""
    p = subprocess.run([_binary(), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"nbv {' '.join(map(str, args))} failed ({p.returncode}):\n{p.stderr}")
    return p


def run_json(*args):
    return json.loads(run_nbv(*args).stdout)


def read_csv(path):
    """A CSV of nbv's dialect as a list of dicts of strings (the exact text of each field)."""
    lines = Path(path).read_text().splitlines()
    header = lines[0].split(",")
    return [dict(zip(header, line.split(","))) for line in lines[1:]]
