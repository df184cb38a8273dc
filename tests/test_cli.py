"""The ``pbrviz`` command line (errors are for people: docs/guide/cli.md): devices, models, and bad input
answered with one line on stderr, exit status 2, no traceback, no file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import pbrviz

ENTRY = Path(sys.executable).with_name("pbrviz")


def _run(*args, cwd=None, module=False):
    cmd = [sys.executable, "-m", "pbrviz_apps.cli", *args] if module or not ENTRY.exists() \
        else [str(ENTRY), *args]
    env = dict(os.environ, PYVISTA_OFF_SCREEN="true")
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=cwd, env=env)


def test_entry_point_installed():
    assert ENTRY.exists(), f"{ENTRY} missing: the [project.scripts] entry point is not installed"


def test_devices_marks_device_in_use():
    r = _run("devices")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    marked = [ln for ln in lines if ln.startswith("* [")]
    assert len(marked) == 1, r.stdout            # exactly one device row is marked
    assert any(ln.startswith("* in use:") for ln in lines)
    assert "Portable Computing Language" in r.stdout or "PYOPENCL_CTX" in r.stdout


def test_models_lists_every_preset():
    r = _run("models", module=True)
    assert r.returncode == 0, r.stderr
    names = [ln.split()[0] for ln in r.stdout.splitlines() if ln.strip()]
    assert names == list(pbrviz.MODELS)


@pytest.mark.parametrize("args, needle", [
    (("render", "nosuchscene"), "unknown scene 'nosuchscene'"),
    (("render", "/nonexistent/scene.toml"), "scene file not found"),
    (("render", "spheres", "--model", "cook"), "unknown model 'cook'"),
    (("render", "spheres", "--size", "big"), "size"),
])
def test_bad_input_one_line_exit_2(tmp_path, args, needle):
    out = tmp_path / "x.png"
    r = _run(*args, "-o", str(out), cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("pbrviz render: error:") and needle in lines[0], lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []   # nothing written half-way


def test_usage_errors_exit_2_without_traceback():
    """argparse's own errors (unknown command) also exit 2 with no traceback; they
    print argparse's usage line before the one error line."""
    r = _run("nosuchcommand")
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    err = [ln for ln in r.stderr.splitlines() if "error:" in ln]
    assert len(err) == 1 and "invalid choice: 'nosuchcommand'" in err[0]


def test_render_rgba_writes_alpha_from_coverage(tmp_path):
    """--rgba: a PNG whose alpha is the coverage (255 on the scene, 0 on the background)
    and whose colours are the plain render's (expected: pbrviz.render's image and mask)."""
    pytest.importorskip("pyopencl")
    from PIL import Image

    import numpy as np

    out = tmp_path / "s.png"
    r = _run("render", "spheres", "--size", "64x48", "--rgba", "-o", str(out))
    assert r.returncode == 0, r.stderr
    im = np.asarray(Image.open(out))
    ref = pbrviz.render("spheres", size=(64, 48))
    assert im.shape == (48, 64, 4)
    assert np.array_equal(im[..., :3], ref.image)
    assert np.array_equal(im[..., 3], np.where(ref.mask, 255, 0))
    bad = _run("render", "spheres", "--size", "64x48", "--rgba", "-o", str(tmp_path / "s.npy"))
    assert bad.returncode == 2 and "--rgba" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "s.npy").exists()
