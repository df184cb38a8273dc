"""VTK's clear coat and anisotropy against pbrviz's ``vtk`` layers, on VTK's own surface (pbrviz.crosscheck).

VTK gets the materials' coat (``SetCoatStrength``, ``SetCoatRoughness``, ``SetCoatIOR``,
``SetCoatColor``) and anisotropy (``SetAnisotropy``, ``SetAnisotropyRotation``) with the
spheres' point tangents dP/du (pbrviz.render.vtk_backend.vtk_render); the cross-check
reads VTK's interpolated tangents back with the surface and shades the layer rows of
the ``vtk-bytes`` model with them (pbrviz.brdf.layer, the ``vtk`` coat and anisotropy
conventions). Measured on VTK 9.7.2 / Mesa llvmpipe with these spheres and a second
light: 100 % of the interior pixels identical at 64 x 48, 160 x 120 and 320 x 240, also
with a coat of roughness 0.01 to 0.5, anisotropy 0.3 to 1 and rotation 0.3; a coat of
roughness 0.005 or 0 puts 1 of 3388 pixels one level off at 160 x 120 (there pbrviz's
coat alpha is floored at ALPHA_MIN = 0.01^2, VTK's D has no floor). The bound below is
the cross-check's usual one: identical, or one level on rounding ties.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("pyvista")

import pbrviz  # noqa: E402
from pbrviz.crosscheck import crosscheck  # noqa: E402
from pbrviz.render.vtk_backend import quantize_colors, render_vtk_frame, vtk_expressible  # noqa: E402
from pbrviz.scene.types import Camera, PointLight, Scene, Sphere  # noqa: E402

MATS = {"coat": pbrviz.Material(base_color=(0.6, 0.1, 0.1), roughness=0.6, clearcoat=1.0, clearcoat_roughness=0.15,
                                clearcoat_ior=1.5, clearcoat_color=(1.0, 0.9, 0.8)),
        "brushed": pbrviz.Material(base_color=(0.9, 0.9, 0.9), metallic=1.0, roughness=0.35, anisotropy=0.8,
                                   anisotropy_rotation=0.125)}


def _scene(mats=MATS):
    return Scene(objects=[Sphere(center=(-1.1, 0, 0), radius=1.0, material="coat"),
                          Sphere(center=(1.1, 0, 0), radius=1.0, material="brushed")],
                 materials=mats, lights=[PointLight(position=(2, 3, 5), intensity=30.0)],
                 camera=Camera(position=(0, 0, 6.5), focal_point=(0, 0, 0), view_up=(0, 1, 0), view_angle=40),
                 ambient=(0.0, 0.0, 0.0), model="vtk", width=64, height=48)


@pytest.fixture(scope="module")
def layered():
    return crosscheck(_scene())


def test_coat_and_anisotropy_match_vtk(layered):
    rep = layered
    assert rep.not_matched == []                       # nothing dropped: VTK draws both layers
    assert rep.interior_pixels > 300                   # both spheres' interiors (188 each)
    assert rep.max_byte_diff <= 1 and rep.identical_fraction >= 0.999
    d = np.abs(rep.vtk_image.astype(int) - rep.pbrviz_image.astype(int)).max(-1)
    for cols in (slice(0, 32), slice(32, 64)):         # the coated sphere, the brushed one
        assert rep.interior[:, cols].sum() > 150 and d[:, cols][rep.interior[:, cols]].max() <= 1


def _vtk_image(scene):
    s2, _ = vtk_expressible(scene)
    s2, _ = quantize_colors(s2)
    return render_vtk_frame(s2, scene.width, scene.height, surface=False).image


def test_vtk_draws_the_layers(layered):
    """The match is the layers', not two renderers drawing the base: VTK's frame of the same
    spheres without coat and anisotropy differs on most of their pixels, and so does the
    brushed sphere's with its tangent turned a quarter further, which pbrviz matches too
    (the rotation's sense; measured: 100 % of the coated sphere's interior and 97 % of the
    brushed one's change without the layers, 98 % of the brushed one's when turned)."""
    inner = layered.interior
    base = _vtk_image(_scene({k: m.replace(clearcoat=0.0, anisotropy=0.0) for k, m in MATS.items()}))
    changed = np.any(base != layered.vtk_image, axis=-1)
    assert changed[:, :32][inner[:, :32]].mean() > 0.9              # the coated sphere
    assert changed[:, 32:][inner[:, 32:]].mean() > 0.9              # the brushed sphere
    turned = crosscheck(_scene({**MATS, "brushed": MATS["brushed"].replace(anisotropy_rotation=0.375)}))
    changed = np.any(turned.vtk_image != layered.vtk_image, axis=-1)
    assert changed[:, 32:][inner[:, 32:]].mean() > 0.9
    assert turned.max_byte_diff <= 1 and turned.identical_fraction >= 0.999


def test_sheen_is_the_layer_vtk_lacks():
    """Coat and anisotropy go to VTK as they are; sheen is dropped, in one line."""
    mats = {**MATS, "coat": MATS["coat"].replace(sheen_color=(0.5, 0.5, 0.5), sheen_roughness=0.5)}
    s2, changes = vtk_expressible(dataclasses.replace(_scene(mats), model="filament"))
    assert s2.materials["coat"].clearcoat == 1.0 and s2.materials["brushed"].anisotropy == 0.8
    assert s2.materials["coat"].sheen_color == (0.0, 0.0, 0.0)
    assert "materials['coat']: sheen: VTK's PBR mode has no sheen layer (compared without)" in changes
