"""The "mujoco" plant is optional: ``import etzd`` never imports MuJoCo, and without it the plant says how to get it.

These tests run whether or not MuJoCo is installed (each in a fresh interpreter).
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import etzd

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _python(code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)


def test_mujoco_is_a_registered_plant():
    assert "mujoco" in etzd.PLANTS
    assert not etzd.PLANTS["mujoco"].compiled  # a Python plant (its run compiles through its compiled_step)


def test_import_etzd_does_not_import_mujoco():
    proc = _python("import sys, etzd; etzd.PLANTS['mujoco']; print('mujoco' in sys.modules)")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "False"


def test_without_mujoco_the_plant_names_the_extra():
    proc = _python(
        "import sys; sys.modules['mujoco'] = None\n"  # what a missing package looks like to import
        "import etzd\n"
        "try:\n"
        "    etzd.simulate(etzd.StewartPlatform.default(), 'ellipse', etzd.ZD(lam=100), plant='mujoco')\n"
        "except etzd.EtzdError as exc:\n"
        "    print(type(exc).__name__, exc, sep='|')\n"
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "EtzdError|plant 'mujoco' needs MuJoCo: pip install 'etzd[mujoco]'"
