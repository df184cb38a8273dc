"""The layering rules of DESIGN.md, read off the import statements of every module.

Every ``import`` / ``from ... import`` in every module of ``pbrviz/`` and
``apps/`` is collected with :mod:`ast` -- module level and inside function
bodies alike (pbrviz imports its heavy dependencies lazily, so most of them are
in function bodies) -- and checked against who may import what:

* ``pyopencl``: only the OpenCL runtime, ``pbrviz/cl/``;
* ``pyvista`` / ``vtk`` / ``vtkmodules``: only ``pbrviz/_pyvista.py`` (the one
  lazy import of them) and the apps; ``pbrviz._pyvista`` itself only by the
  rendering / plotting layer (``render/vtk_backend/``, ``lobes.py``, ``lobe_plot.py``, ``figures/``);
* ``matplotlib``: only the plotting modules;
* ``PIL`` (Pillow): only the modules that write or compose PNG files;
* the OpenCL runtime does not import the render pipeline (no cl <-> render cycle);
* the environment value (``pbrviz/envmap.py``) sits below the scene, the OpenCL
  runtime and the IBL passes: scene/ and cl/ never import ibl/; ibl/ never imports
  render/, and render/ outside vtk_backend/ never imports vtk_backend/ (no cycle among
  them); only the Renderer calls the Renderer's private methods;
* a module longer than ~500 lines says why in its opening docstring
  (a line starting with ``Length:``).

A new module that needs one of these adds itself to the table below, where a
reviewer sees it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: heavy dependency -> path prefixes (relative to the repository) allowed to import it
ALLOWED = {
    "pyopencl": ("pbrviz/cl/",),
    "pyvista": ("pbrviz/_pyvista.py", "apps/"),
    "vtk": ("pbrviz/_pyvista.py", "apps/"),
    "vtkmodules": ("pbrviz/_pyvista.py", "apps/"),
    "pbrviz._pyvista": ("pbrviz/render/vtk_backend/", "pbrviz/lobes.py", "pbrviz/lobe_plot.py",
                        "pbrviz/figures/"),
    "matplotlib": ("pbrviz/plots.py", "pbrviz/stress/plots.py", "pbrviz/figures/", "pbrviz/bench.py",
                   "pbrviz/crosscheck.py", "pbrviz/lobe_plot.py", "apps/"),
    "PIL": ("pbrviz/figures/common.py", "pbrviz/render/result.py", "pbrviz/render/montage.py", "apps/"),
}
#: modules allowed past MAX_LINES without a "Length:" reason, each with why (temporary)
MAX_LINES = 500
LONG_PENDING = {
    "apps/explorer/desktop.py": "the explorer's window, being reworked by the explorer work (issue 16)",
    "apps/explorer/state.py": "the explorer's settings and controller, being reworked (issue 16)",
    "pbrviz/bench.py": "grew past 500 lines with the explorer-latency paths (issue 13); split or reason pending",
    "pbrviz/brdf/multiscatter.py": "energy compensation tables, landed at 570 lines (issue 14); reason pending",
}


def _modules():
    for top in ("pbrviz", "apps"):
        yield from sorted((REPO / top).rglob("*.py"))


def _module_name(path: Path) -> str:
    rel = path.relative_to(REPO).with_suffix("")
    parts = list(rel.parts)
    parts[0] = {"apps": "pbrviz_apps"}.get(parts[0], parts[0])
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports_of(path: Path) -> set[str]:
    """Absolute names of every module imported anywhere in ``path`` (relative imports resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    pkg = _module_name(path).split(".")
    if path.name != "__init__.py":
        pkg = pkg[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
                if node.module is None:     # from . import x: x may be a module
                    out.update(f"{mod}.{a.name}" for a in node.names)
            else:
                mod = node.module
            out.add(mod)
    return out


def _matches(name: str, dep: str) -> bool:
    return name == dep or name.startswith(dep + ".")


def test_imports_of_reads_function_bodies(tmp_path):
    """The collector sees lazy imports and resolves relative ones (else the rules prove nothing)."""
    pkg = REPO / "pbrviz" / "cl" / "device.py"
    assert "pyopencl" in imports_of(pkg)                       # imported inside get_context()
    assert "pbrviz.cl.device" in imports_of(REPO / "pbrviz" / "cl" / "launch.py")
    assert "pbrviz.constants" in imports_of(REPO / "pbrviz" / "cl" / "raycast.py")


@pytest.mark.parametrize("dep", sorted(ALLOWED))
def test_who_imports_heavy_dependencies(dep):
    bad = []
    for path in _modules():
        rel = path.relative_to(REPO).as_posix()
        if any(_matches(n, dep) for n in imports_of(path)) and not rel.startswith(ALLOWED[dep]):
            bad.append(rel)
    assert not bad, f"{dep} is imported by {bad}; allowed only in {ALLOWED[dep]} (tests/test_layering.py)"


def test_cl_does_not_import_the_render_pipeline():
    for path in sorted((REPO / "pbrviz" / "cl").rglob("*.py")):
        bad = sorted(n for n in imports_of(path) if _matches(n, "pbrviz.render"))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}: pbrviz.cl sits below pbrviz.render"


#: who may not import whom, below the render layer: (importer's path prefix, forbidden
#: module, why); the layers are envmap < scene, cl < ibl < render < render.vtk_backend
BELOW = (
    ("pbrviz/scene/", "pbrviz.ibl", "the Environment value is pbrviz.envmap, below scene/"),
    ("pbrviz/cl/", "pbrviz.ibl", "the Environment value is pbrviz.envmap, below cl/"),
    ("pbrviz/envmap", "pbrviz.ibl", "pbrviz.envmap is the environment value, below ibl/"),
    ("pbrviz/envmap", "pbrviz.scene", "pbrviz.envmap is the environment value, below scene/"),
    ("pbrviz/ibl/", "pbrviz.render", "ibl/ exposes passes; render/ composes the frames"),
    ("pbrviz/render/", "pbrviz.render.vtk_backend", "the VTK backend sits on top of render/"),
)


@pytest.mark.parametrize("prefix, dep, why", BELOW, ids=[f"{a}-{b}" for a, b, _ in BELOW])
def test_lower_layers_do_not_import_higher_ones(prefix, dep, why):
    bad = []
    for path in _modules():
        rel = path.relative_to(REPO).as_posix()
        if not rel.startswith(prefix) or (dep == "pbrviz.render.vtk_backend"
                                          and rel.startswith("pbrviz/render/vtk_backend/")):
            continue
        bad += [f"{rel} -> {n}" for n in sorted(imports_of(path)) if _matches(n, dep)]
    assert not bad, f"{why}: {bad}"


def test_render_ibl_and_vtk_backend_have_no_import_cycle():
    """The package graph of envmap, scene, cl, ibl, render and render.vtk_backend (every
    import, module level and in function bodies) has no cycle."""
    units = ("pbrviz.render.vtk_backend", "pbrviz.render", "pbrviz.ibl", "pbrviz.cl", "pbrviz.scene",
             "pbrviz.envmap")

    def unit(name):
        return next((u for u in units if _matches(name, u)), None)

    edges = {}
    for path in _modules():
        src = unit(_module_name(path))
        for n in imports_of(path):
            dst = unit(n)
            if src and dst and dst != src:
                edges.setdefault(src, set()).add(dst)
    seen, stack = set(), []

    def visit(u):
        assert u not in stack, f"import cycle: {' -> '.join(stack[stack.index(u):] + [u])}"
        if u in seen:
            return
        stack.append(u)
        for v in sorted(edges.get(u, ())):
            visit(v)
        stack.pop()
        seen.add(u)

    for u in units:
        visit(u)
    assert "pbrviz.ibl" in edges["pbrviz.render"]        # the check saw the edges it orders


#: modules still calling a Renderer's private method, each with why (temporary)
PRIVATE_PENDING = {
    "pbrviz/bench.py": "frame parts reads r._material_table; models.material_table gives the same "
                       "table (pending the bench module's split)",
}


def test_only_the_renderer_calls_its_private_methods():
    """Renderer's underscore methods are called from pbrviz/render/api.py only (other modules,
    the explorer included, go through render / shade_gbuffer)."""
    api = REPO / "pbrviz" / "render" / "api.py"
    tree = ast.parse(api.read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Renderer")
    private = {f.name for f in cls.body if isinstance(f, ast.FunctionDef)
               and f.name.startswith("_") and not f.name.startswith("__")}
    assert {"_shade", "_render_fused"} <= private
    bad = []
    for path in _modules():
        if path == api or path.relative_to(REPO).as_posix() in PRIVATE_PENDING:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and node.attr in private:
                bad.append(f"{path.relative_to(REPO)}:{node.lineno} .{node.attr}")
    assert not bad, f"the Renderer's private methods called from outside it: {bad}"


def test_library_does_not_import_the_apps():
    for path in sorted((REPO / "pbrviz").rglob("*.py")):
        bad = sorted(n for n in imports_of(path) if _matches(n, "pbrviz_apps") or _matches(n, "apps"))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}: the library must not depend on the apps"


def test_the_apps_have_one_import_name():
    """The apps package is ``pbrviz_apps`` (as installed); ``apps`` only works from a checkout."""
    for path in sorted((REPO / "tests").glob("*.py")) + list(_modules()):
        bad = sorted(n for n in imports_of(path) if _matches(n, "apps"))
        assert not bad, f"{path.relative_to(REPO)} imports {bad}: import the apps as pbrviz_apps"


def test_long_modules_say_why():
    too_long = []
    for path in _modules():
        rel = path.relative_to(REPO).as_posix()
        text = path.read_text()
        n = text.count("\n")
        if n <= MAX_LINES:
            assert rel not in LONG_PENDING, f"{rel} is short now: remove it from LONG_PENDING"
            continue
        doc = ast.get_docstring(ast.parse(text)) or ""
        if rel in LONG_PENDING or any(line.startswith("Length:") for line in doc.splitlines()):
            continue
        too_long.append(f"{rel} ({n} lines)")
    missing = [rel for rel in LONG_PENDING if not (REPO / rel).exists()]
    assert not missing, f"LONG_PENDING names files that are gone: {missing}"
    assert not too_long, (f"modules over {MAX_LINES} lines without a 'Length:' reason in their "
                          f"docstring: {too_long}")
