"""Scenes: dataclasses, TOML / dict / glTF loading, built-in scenes."""

from .types import (Camera, DirectionalLight, Display, Mesh, Plane, PointLight, Scene, Sphere,
                    SpotLight)

__all__ = ["Camera", "PointLight", "DirectionalLight", "SpotLight", "Sphere", "Plane", "Mesh",
           "Display", "Scene"]
