"""After a plain, NON-editable install the kernels are found (pbrviz/kernels in
the wheel) and a BRDF evaluates on the OpenCL backend, from outside the repo.

The wheel is built from a copy of the tracked + untracked-not-ignored files
(what a fresh clone would contain), so a stale build/ folder in the checkout
can neither leak into nor hide from the test.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_PROBE = r"""
import json, sys, numpy as np
import pbrviz
from pbrviz.kernel_source import kernel_dir
f = pbrviz.eval_brdf("exact", pbrviz.Material(roughness=0.5), [0.0, 0.0, 1.0], [0.0, 0.0, 1.0],
                     backend="opencl")
# compensation: the program's albedo table comes from the wheel's data/ms_albedo.npz
kc = pbrviz.eval_brdf(pbrviz.model("exact").replace(multiscatter="kulla-conty"), pbrviz.Material(roughness=0.5),
                      [0.6, 0.0, 0.8], [0.0, 0.0, 1.0], backend="opencl")
print(json.dumps({"pbrviz": pbrviz.__file__, "kernels": str(kernel_dir()), "f": f.tolist(),
                  "kc": kc.tolist()}))
"""


def _source_copy(dest: Path) -> Path:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=REPO,
                           capture_output=True, check=True).stdout.decode().split("\0")
    for rel in filter(None, files):
        src = REPO / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel)
    return dest


def _build_wheel(src: Path, out: Path) -> Path:
    base = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--disable-pip-version-check",
            "-q", "-w", str(out), str(src)]
    # without build isolation when the venv has a recent setuptools + wheel;
    # otherwise with isolation (pip fetches setuptools>=68 and wheel from PyPI)
    r = subprocess.run(base[:4] + ["--no-build-isolation"] + base[4:], capture_output=True,
                       text=True, timeout=180)
    if r.returncode != 0:
        r = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"pip wheel failed:\n{r.stdout}\n{r.stderr}"
    wheels = list(out.glob("pbrviz-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def test_wheel_install_finds_kernels(tmp_path):
    src = _source_copy(tmp_path / "src")
    wheel = _build_wheel(src, tmp_path / "dist")

    names = zipfile.ZipFile(wheel).namelist()
    kernels = {Path(n).name for n in names if n.startswith("pbrviz/kernels/")}
    repo_kernels = {p.name for p in (REPO / "kernels").iterdir() if p.suffix in (".cl", ".h")}
    assert repo_kernels <= kernels, f"kernels missing from the wheel: {repo_kernels - kernels}"
    assert any(n.startswith("pbrviz/data/") for n in names), "pbrviz/data missing from the wheel"
    repo_data = {p.name for p in (REPO / "data").rglob("*") if p.is_file()
                 and p.suffix in (".obj", ".ply", ".stl", ".glb", ".gltf", ".toml", ".md",
                                  ".csv", ".json", ".npz")}
    wheel_data = {Path(n).name for n in names if n.startswith("pbrviz/data/")}
    assert repo_data <= wheel_data, f"data files missing from the wheel: {repo_data - wheel_data}"

    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index",
                        "--disable-pip-version-check", "-q", "--target", str(target), str(wheel)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr

    run_dir = tmp_path / "elsewhere"
    run_dir.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONSAFEPATH")}
    env["PYTHONPATH"] = str(target)
    r = subprocess.run([sys.executable, "-c", _PROBE], cwd=run_dir, env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert Path(res["pbrviz"]).resolve().is_relative_to(target.resolve()), res["pbrviz"]
    assert Path(res["kernels"]).resolve().is_relative_to(target.resolve()), res["kernels"]
    assert Path(res["kernels"]).name == "kernels" and Path(res["kernels"]).parent.name == "pbrviz"
    # the installed copy gives the checkout's float64 value (GGX peak 1/(pi 0.25^2) G F / 4 + diffuse)
    expect, expect_kc = pbrviz_expect()
    assert all(abs(a - b) <= 1e-5 * abs(b) for a, b in zip(res["f"][0], expect))
    assert all(abs(a - b) <= 1e-5 * abs(b) for a, b in zip(res["kc"][0], expect_kc))


def pbrviz_expect():
    import pbrviz

    mat = pbrviz.Material(roughness=0.5)
    kc = pbrviz.model("exact").replace(multiscatter="kulla-conty")
    return (pbrviz.eval_brdf("exact", mat, [0.0, 0.0, 1.0], [0.0, 0.0, 1.0])[0].tolist(),
            pbrviz.eval_brdf(kc, mat, [0.6, 0.0, 0.8], [0.0, 0.0, 1.0])[0].tolist())


def test_every_package_directory_is_listed_in_pyproject():
    """A new subpackage missing from pyproject.toml ``packages`` would be left out of the
    wheel silently (the editable install still finds it); catch it without building."""
    import tomllib

    cfg = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(cfg["packages"])
    dirs = {v: k for k, v in cfg["package-dir"].items()}   # folder -> package name
    found = set()
    for init in list((REPO / "pbrviz").rglob("__init__.py")) + list((REPO / "apps").rglob("__init__.py")):
        rel = init.parent.relative_to(REPO).parts
        top = dirs[rel[0]]
        found.add(".".join((top,) + rel[1:]))
    assert found - listed == set(), f"packages missing from pyproject.toml: {sorted(found - listed)}"
