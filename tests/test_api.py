"""Material / BRDFModel / preset API: validation messages, MODELS content,
and no heavy work at import (docs/design/architecture.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pbrviz
from pbrviz.models import _CHOICES

# (parameter, lowest allowed, highest allowed, low end open) as documented in Material
SCALARS = [
    ("metallic", 0.0, 1.0, False),
    ("roughness", 0.0, 1.0, False),
    ("ior", 1.0, 4.0, True),
    ("ao", 0.0, 1.0, False),
    ("diffuse_strength", 0.0, 10.0, False),
    ("specular_strength", 0.0, 10.0, False),
    ("shininess", 1.0, 1.0e4, False),
    ("ambient_strength", 0.0, 1.0, False),
]
RGBS = [("base_color", 0.0, 1.0), ("edge_tint", 0.0, 1.0)]

any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)


def _inside(v, lo, hi, lo_open):
    return math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi


@pytest.mark.parametrize("param, lo, hi, lo_open", SCALARS)
@settings(max_examples=60, deadline=None)
@given(v=any_float)
def test_material_scalar_validation(param, lo, hi, lo_open, v):
    """Every value inside the documented range is accepted as is; every other value
    (NaN and +-Inf included) raises ValueError naming the parameter and the range."""
    if _inside(v, lo, hi, lo_open):
        assert getattr(pbrviz.Material(**{param: v}), param) == v
        return
    with pytest.raises(ValueError) as e:
        pbrviz.Material(**{param: v})
    msg = str(e.value)
    assert f"Material {param}" in msg
    if math.isfinite(v):
        rng = f"({lo}, {hi}]" if lo_open else f"[{lo}, {hi}]"
        assert rng in msg, msg
    else:
        assert "finite" in msg


@pytest.mark.parametrize("param, lo, hi", RGBS)
@settings(max_examples=60, deadline=None)
@given(v=st.lists(any_float, min_size=3, max_size=3))
def test_material_rgb_validation(param, lo, hi, v):
    if all(math.isfinite(x) and lo <= x <= hi for x in v):
        assert getattr(pbrviz.Material(**{param: v}), param) == tuple(v)
        return
    with pytest.raises(ValueError, match=f"Material {param}"):
        pbrviz.Material(**{param: v})


@settings(max_examples=40, deadline=None)
@given(eta=st.lists(any_float, min_size=3, max_size=3), k=st.lists(any_float, min_size=3, max_size=3))
def test_material_eta_k_validation(eta, k):
    ok = (all(math.isfinite(x) and 1e-3 <= x <= 100 for x in eta)
          and all(math.isfinite(x) and 0 <= x <= 100 for x in k))
    if ok:
        m = pbrviz.Material(eta=eta, k=k)
        assert m.eta == tuple(eta) and m.k == tuple(k)
    else:
        with pytest.raises(ValueError, match=r"Material (eta|k) must"):
            pbrviz.Material(eta=eta, k=k)


def test_material_messages():
    with pytest.raises(ValueError, match=r"^Material roughness must be in \[0.0, 1.0\], got 1.5$"):
        pbrviz.Material(roughness=1.5)
    with pytest.raises(ValueError, match=r"Material ior must be in \(1.0, 4.0\], got 1.0"):
        pbrviz.Material(ior=1.0)
    with pytest.raises(ValueError, match="Material metallic must be finite"):
        pbrviz.Material(metallic=float("nan"))
    with pytest.raises(ValueError, match="Material roughness must be a number"):
        pbrviz.Material(roughness="rough")
    with pytest.raises(ValueError, match="one number or 3 numbers"):
        pbrviz.Material(base_color=(0.1, 0.2))
    with pytest.raises(ValueError, match="eta and k go together"):
        pbrviz.Material(eta=(1, 1, 1))
    with pytest.raises(ValueError, match=r"per channel"):
        pbrviz.Material(base_color=(0.1, 0.2, 1.5))
    # replace() validates again
    with pytest.raises(ValueError, match="Material metallic"):
        pbrviz.Material().replace(metallic=2.0)
    assert pbrviz.Material(base_color=0.8).base_color == (0.8, 0.8, 0.8)


@pytest.mark.parametrize("key", sorted(_CHOICES))
def test_brdfmodel_choice_validation(key):
    allowed = _CHOICES[key]
    for v in allowed:
        assert getattr(pbrviz.BRDFModel("m", **{key: v}), key) == v
    with pytest.raises(ValueError) as e:
        pbrviz.BRDFModel("m", **{key: "nonsense"})
    assert str(e.value) == f"BRDFModel {key}='nonsense' is not one of: {', '.join(allowed)}"
    with pytest.raises(ValueError, match=f"BRDFModel {key}="):
        pbrviz.model("exact").replace(**{key: "nonsense"})


def test_brdfmodel_min_roughness():
    with pytest.raises(ValueError, match=r"min_roughness must be in \[0, 1\]"):
        pbrviz.BRDFModel("m", min_roughness=1.5)
    m = pbrviz.model("exact").replace(F="one", diffuse="none")
    assert m.name == "exact+F=one,diffuse=none" and m.F == "one"
    assert pbrviz.model(m) is m


def test_unknown_model_message():
    with pytest.raises(ValueError) as e:
        pbrviz.model("cook")
    assert str(e.value) == ("unknown model 'cook'; the presets are: learnopengl, vtk, filament, "
                            "exact, phong, blinn-phong, phong-normalized, blinn-phong-normalized")


def test_models_content():
    """Models are data (docs/design/architecture.md): presets for the seed, VTK, Filament, pbrt/Mitsuba's exact
    model, Phong and Blinn-Phong (plus their energy-normalised forms)."""
    assert pbrviz.MODELS == ("learnopengl", "vtk", "filament", "exact", "phong", "blinn-phong",
                             "phong-normalized", "blinn-phong-normalized")
    for name in pbrviz.MODELS:
        m = pbrviz.model(name)
        assert m.name == name and m.description
        assert set(m.cl_defines()) == {"MODEL_KIND", "MODEL_D", "MODEL_G", "MODEL_F",
                                       "MODEL_DIFFUSE", "MODEL_HORIZON", "MODEL_DENOM"}
    seed = pbrviz.model("learnopengl")
    assert (seed.D, seed.G, seed.alpha_g, seed.F, seed.diffuse, seed.denominator) == (
        "ggx", "schlick-ggx", "k-direct", "schlick", "seed", "seed")
    vtk = pbrviz.model("vtk")
    assert (vtk.G, vtk.alpha_g, vtk.f90, vtk.horizon) == ("vtk", "roughness",
                                                           "occlusion-edge-tint", "vtk")
    fil = pbrviz.model("filament")
    assert (fil.G, fil.diffuse, fil.min_roughness) == ("smith-correlated", "lambert", 0.045)
    assert pbrviz.model("exact").F == "exact"
    assert not pbrviz.model("phong").reciprocal and not pbrviz.model("phong").energy_conserving


def test_roughness_to_alpha():
    assert pbrviz.roughness_to_alpha(0.5) == 0.25
    np.testing.assert_array_equal(pbrviz.roughness_to_alpha(np.array([0.0, 1.0])), [0.0, 1.0])


def test_eval_argument_errors():
    with pytest.raises(ValueError, match="backend must be one of numpy, opencl"):
        pbrviz.eval_brdf("exact", pbrviz.Material(), [0, 0, 1], [0, 0, 1], backend="cuda")
    with pytest.raises(TypeError, match="material must be a pbrviz.Material"):
        pbrviz.eval_brdf("exact", {"roughness": 0.5}, [0, 0, 1], [0, 0, 1])
    with pytest.raises(ValueError, match=r"cos_theta_o must be in \(0, 1\]"):
        pbrviz.directional_albedo("exact", pbrviz.Material(), 0.0)
    with pytest.raises(ValueError, match="samples must be at least 64"):
        pbrviz.directional_albedo("exact", pbrviz.Material(), 0.5, samples=10)


_IMPORT_PROBE = r"""
import json, sys
import pbrviz, pbrviz.cl, pbrviz.brdf, pbrviz.models, pbrviz.evaluate, pbrviz.kernel_source
from pbrviz.cl import device
heavy = sorted(m for m in ("pyvista", "vtk", "pyopencl", "vtkmodules", "matplotlib")
               if m in sys.modules)
print(json.dumps({"state": sorted(device._state), "heavy": heavy}))
"""


def test_import_is_cheap():
    """No heavy work at import: importing pbrviz (and pbrviz.cl) makes no OpenCL context and
    does not import pyvista / vtk / pyopencl (checked in a fresh interpreter)."""
    out = subprocess.run([sys.executable, "-c", _IMPORT_PROBE], capture_output=True, text=True,
                         timeout=60, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["state"] == [], f"an OpenCL context was made at import: {res['state']}"
    assert res["heavy"] == [], f"import pbrviz pulled in {res['heavy']}"


def test_a_scene_is_drawn_as_it_is_and_changed_by_replace():
    """A Scene checked itself when made: scene_argument hands it out as it is, a frame
    loop draws the same value, and a change is a new value, checked when made (so a bad
    change is refused before anything is drawn)."""
    import dataclasses
    import math

    from pbrviz.render.api import scene_argument
    from pbrviz.scene import load_scene
    from pbrviz.scene.errors import SceneError

    sc = load_scene("phong-vs-pbr")
    assert scene_argument(sc) is sc and scene_argument(sc) is sc
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.lights[0].intensity = 123.0
    brighter = dataclasses.replace(sc, lights=[dataclasses.replace(sc.lights[0], intensity=123.0),
                                               *sc.lights[1:]])
    assert brighter.lights[0].intensity == 123.0 and sc.lights[0].intensity == 300.0
    with pytest.raises(SceneError, match=r"^PointLight: key 'intensity': must be a finite number >= 0, got nan$"):
        dataclasses.replace(sc.lights[0], intensity=math.nan)
