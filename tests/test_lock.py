"""The lock (requirements.lock) and pyproject.toml agree, and make installs from the lock.

apps/tools/lock.py explains the lock; these tests keep a fresh clone installing the
versions the suite passed with.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import re
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("lock", ROOT / "apps" / "tools" / "lock.py")
lock = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(lock)


def test_lock_agrees_with_pyproject():
    assert lock.disagreements() == []


def test_disagreements_are_found():
    pins = lock.read_lock()
    reqs = [Requirement("numpy>=1.26"), Requirement("vtk>=9.3")]
    missing = {k: v for k, v in pins.items() if k != "vtk"}
    assert lock.disagreements(missing, reqs) == [
        "vtk: declared in pyproject.toml (vtk>=9.3) but not pinned in requirements.lock"]
    old = dict(pins, numpy=Version("1.20.0"))
    assert lock.disagreements(old, reqs) == [
        "numpy: requirements.lock pins 1.20.0, outside pyproject.toml's >=1.26"]


def test_lock_lines_are_exact_pins(tmp_path):
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        if line and not line.startswith("#"):
            assert re.fullmatch(r"[A-Za-z0-9_.\-]+==[A-Za-z0-9_.+!\-]+", line), line
    bad = tmp_path / "bad.lock"
    bad.write_text("numpy>=2\n")
    with pytest.raises(ValueError, match="bad.lock:1: 'numpy>=2' is not a 'name==version' pin"):
        lock.read_lock(bad)


def test_makefile_installs_from_the_lock_with_the_locked_extras():
    mk = (ROOT / "Makefile").read_text()
    assert "LOCK   := requirements.lock" in mk
    assert "-c $(LOCK) -e \".[$(EXTRAS)]\"" in mk
    extras = re.search(r"^EXTRAS := (\S+)$", mk, re.M).group(1).split(",")
    assert tuple(extras) == lock.EXTRAS


@pytest.mark.skipif(os.environ.get("PBRVIZ_UNLOCKED") == "1",
                    reason="make upgrade tests the newest versions before it writes the lock")
def test_the_environment_is_the_locked_one():
    # make test's .venv is installed with -c requirements.lock: every declared
    # dependency is the pinned version (a hand-upgraded .venv fails here: make clean)
    pins = lock.read_lock()
    for r in lock.project_requirements():
        name = canonicalize_name(r.name)
        assert Version(importlib.metadata.version(r.name)) == pins[name], r.name
