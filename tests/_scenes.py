"""Scenes several test files use (imported by name: pytest puts tests/ on sys.path)."""

from __future__ import annotations

import numpy as np
import pytest


def shiny_meshes(position=(0.5, -6, 3)):
    """A glTF scene of icosphere, box and torus, shiny Phong (0.2 % of its
    pixels were 6e-4 off the float64 reference before mesh hits were refined in float64)."""
    trimesh = pytest.importorskip("trimesh")
    from pbrviz.models import Material
    from pbrviz.scene import Camera, Mesh, PointLight, Scene

    def mesh(tm, off):
        return Mesh(vertices=np.asarray(tm.vertices) + off, faces=np.asarray(tm.faces),
                    normals=np.asarray(tm.vertex_normals), material="shiny")

    objs = [mesh(trimesh.creation.icosphere(subdivisions=3), (-2.2, 0, 0)),
            mesh(trimesh.creation.box(extents=(1.4, 1.4, 1.4)), (0, 0, 0)),
            mesh(trimesh.creation.torus(major_radius=0.8, minor_radius=0.3), (2.2, 0, 0))]
    return Scene(camera=Camera(position=position, focal_point=(0, 0, 0)), objects=objs,
                 lights=[PointLight((3, -4, 6), (1, 1, 1), 60.0), PointLight((-4, -3, 2), (1, 1, 1), 30.0)],
                 materials={"shiny": Material(name="shiny", base_color=(0.7, 0.3, 0.2), roughness=0.05,
                                              shininess=256.0)},
                 width=128, height=96, model="phong")
