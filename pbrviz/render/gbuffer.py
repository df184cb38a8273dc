"""The G-buffer: what visibility hands to shading (deferred for checking: docs/design/architecture.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["GBuffer"]


@dataclass
class GBuffer:
    """Per-pixel visible surface, row 0 at the top of the image.

    Attributes
    ----------
    position : (H, W, 3) float64 or float32 — world-space hit point
    normal : (H, W, 3) — unit shading normal (barycentric for meshes), turned to
        face the camera when the geometric normal faces away (two-sided, as VTK)
    material_id : (H, W) int32 — index into ``Scene.material_names()``, -1 for background
    mask : (H, W) bool — coverage (a primitive was hit through the pixel centre)
    depth : (H, W) — ray parameter t of the hit (inf for background)
    camera_position : (3,) — for view vectors V = normalize(camera - P), as VTK
        uses even with parallel projection
    """

    position: np.ndarray
    normal: np.ndarray
    material_id: np.ndarray
    mask: np.ndarray
    depth: np.ndarray
    camera_position: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return self.mask.shape
