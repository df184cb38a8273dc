"""VTK's IBL in NumPy, the first half: its parameters, orientation, sampling, BRDF table and SH.

The parts of :mod:`pbrviz.ibl.vtk_model` (which documents what each function
reproduces from VTK 9.7's sources, and re-exports every name here) that the
texture lookups, the prefilter and the shading build on: VTK's IBL parameters
(:data:`VTK_IBL`), the environment's orientation, the Hammersley / GGX
importance samples, the split-sum BRDF table and the 9-coefficient SH
irradiance, each in float64.

Examples
--------
>>> from pbrviz.ibl.vtk_sampling import hammersley
>>> hammersley(4).shape
(4, 2)
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

__all__ = ["VTK_IBL", "PI_GLSL", "INV_2PI_GLSL", "INV_PI_GLSL", "vtk_environment_matrix", "hammersley",
           "importance_sample_ggx", "prefilter_samples", "vtk_lut_rows", "vtk_brdf_lut",
           "vtk_lut_lookup", "vtk_sh9", "vtk_sh_uniforms", "vtk_sh_irradiance"]

#: VTK 9.7's IBL parameters (defaults of vtkPBRLUTTexture, vtkPBRPrefilterTexture,
#: vtkOpenGLPolyDataMapper), as this module reproduces them.
VTK_IBL = {
    "lut_size": 512,             # vtkPBRLUTTexture::LUTSize
    "lut_samples": 1024,         # vtkPBRLUTTexture::LUTSamples
    "lut_format": "RG16 unorm",
    "lut_k": "r^2/2",            # Schlick-GGX k in GeometrySmith
    "irradiance": "SH9 on the CPU, full-resolution map (vtkSphericalHarmonics)",
    "prefilter_levels": 5,       # vtkPBRPrefilterTexture::PrefilterLevels
    "prefilter_max_samples": 512,  # vtkPBRPrefilterTexture::PrefilterMaxSamples
    "prefilter_size": "map height H, level k: H >> k",
    "prefilter_roughness": "k / 5",
    "prefilter_format": "RGB16F",
    "shader_lod": "roughness * (levels - 1) = 4 r",
    "diffuse_weight": "(1 - metallic) * 0.96 * albedo",
}

PI_GLSL = 3.14159265359      # the shaders' own PI constant
INV_2PI_GLSL = 0.1591        # vtkPBRPrefilterTexture's u = atan(z, x) * 0.1591 + 0.5
INV_PI_GLSL = 0.3183         # ... v = asin(y) * 0.3183 + 0.5


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _f16(x):
    """Round to IEEE half precision (GL_RGB16F storage), back to float64."""
    return np.asarray(x, dtype=np.float64).astype(np.float16).astype(np.float64)


def _unorm16(x):
    """Round to 16-bit unsigned normalised (GL_RG16 storage)."""
    return np.rint(np.clip(np.asarray(x, np.float64), 0.0, 1.0) * 65535.0) / 65535.0


# ----------------------------------------------------------------------------- orientation

def vtk_environment_matrix(frame=None) -> np.ndarray:
    """The matrix M for ``vtkRenderer.SetEnvironmentRotationMatrix`` and lookups at M d.

    ``frame`` is the 10-float environment frame of :func:`pbrviz.ibl.env_frame`
    (world-to-environment rotation R, row-major, then the rotation about up in
    radians); None is the identity. pbrviz looks a world direction d up at
    phi(R d) + rotation; VTK looks it up at phi(M d), so M = R_y(-rotation) R
    (R_y(a) = [[cos a, 0, sin a], [0, 1, 0], [-sin a, 0, cos a]] lowers phi by a).

    Examples
    --------
    >>> M = vtk_environment_matrix(np.r_[np.eye(3).ravel(), np.pi / 2])
    >>> np.round(M @ [1.0, 0.0, 0.0], 12).tolist()  # phi 0 is looked up at phi 90°
    [0.0, 0.0, 1.0]
    """
    if frame is None:
        return np.eye(3)
    f = np.asarray(frame, dtype=np.float64).reshape(-1)
    R = f[:9].reshape(3, 3)
    a = -float(f[9])
    c, s = math.cos(a), math.sin(a)
    Ry = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return Ry @ R


# ----------------------------------------------------------------------------- sampling

def _radical_inverse(i):
    """VTK's RadicalInverse_VdC: bit-reversed uint32, float(bits) * 2^-32 (float32 convert)."""
    b = np.asarray(i, dtype=np.uint64) & 0xFFFFFFFF
    b = ((b << 16) | (b >> 16)) & 0xFFFFFFFF
    b = ((b & 0x55555555) << 1) | ((b & 0xAAAAAAAA) >> 1)
    b = ((b & 0x33333333) << 2) | ((b & 0xCCCCCCCC) >> 2)
    b = ((b & 0x0F0F0F0F) << 4) | ((b & 0xF0F0F0F0) >> 4)
    b = ((b & 0x00FF00FF) << 8) | ((b & 0xFF00FF00) >> 8)
    return b.astype(np.float32).astype(np.float64) * 2.3283064365386963e-10


def hammersley(n: int) -> np.ndarray:
    """VTK's Hammersley points (n, 2): (i/n, radical inverse of i), i = 0 .. n-1.

    Examples
    --------
    >>> hammersley(4).tolist()
    [[0.0, 0.0], [0.25, 0.5], [0.5, 0.25], [0.75, 0.75]]
    """
    i = np.arange(int(n))
    return np.stack([i / float(n), _radical_inverse(i)], axis=-1)


def importance_sample_ggx(rd, N, roughness):
    """VTK's ImportanceSampleGGX: half vectors (..., 3) around unit normals N (..., 3).

    alpha = roughness², cos theta = sqrt((1 - y)/(1 + (alpha² - 1) y)),
    phi = 2 pi x; tangent = normalize(cross(up, N)) with up = +z unless
    ``|N.z| >= 0.999`` (then +x), bitangent = cross(N, tangent).
    Examples
    --------
    >>> h = importance_sample_ggx(np.array([[0.3, 0.6], [0.9, 0.1]]), np.array([[0.0, 0.0, 1.0]] * 2), 0.5)
    >>> np.linalg.norm(h, axis=-1).round(12).tolist(), bool((h[:, 2] > 0).all())   # unit, around N
    ([1.0, 1.0], True)
    """
    rd = np.asarray(rd, dtype=np.float64)
    N = np.asarray(N, dtype=np.float64)
    a = float(roughness) ** 2
    phi = 2.0 * PI_GLSL * rd[..., 0]
    y = rd[..., 1]
    cos_t = np.sqrt((1.0 - y) / (1.0 + (a * a - 1.0) * y))
    sin_t = np.sqrt(np.maximum(1.0 - cos_t * cos_t, 0.0))
    hx, hy, hz = np.cos(phi) * sin_t, np.sin(phi) * sin_t, cos_t
    up = np.where((np.abs(N[..., 2]) < 0.999)[..., None], np.array([0.0, 0.0, 1.0]),
                  np.array([1.0, 0.0, 0.0]))
    t = _unit(np.cross(up, N))
    b = np.cross(N, t)
    return _unit(t * hx[..., None] + b * hy[..., None] + N * hz[..., None])


def prefilter_samples(roughness: float, max_samples: int = 512) -> int:
    """VTK's sample count for a prefilter level: int(r max / (0.65 r + 0.35) + 1) in float32.

    Examples
    --------
    >>> [prefilter_samples(k / 5) for k in range(5)]
    [1, 214, 336, 416, 471]
    """
    r = np.float32(roughness)
    return int(r * np.float32(max_samples) / (np.float32(0.65) * r + np.float32(1.0 - 0.65))
               + np.float32(1.0))


# ----------------------------------------------------------------------------- BRDF table

@lru_cache(maxsize=64)
def _lut_row(j: int, size: int, samples: int) -> np.ndarray:
    """One roughness row (size, 2) of VTK's table, unorm16-rounded."""
    r = (j + 0.5) / size
    ndv = (np.arange(size) + 0.5) / size
    rd = hammersley(samples)
    Hs = importance_sample_ggx(rd, np.array([0.0, 0.0, 1.0]), r)         # (S, 3)
    V = np.stack([np.sqrt(1.0 - ndv * ndv), np.zeros(size), ndv], -1)    # (size, 3)
    vdh_raw = V @ Hs.T                                                   # (size, S)
    L = 2.0 * vdh_raw[..., None] * Hs[None] - V[:, None]
    L = L / np.linalg.norm(L, axis=-1, keepdims=True)
    ndl = np.maximum(L[..., 2], 0.0)
    ndh = np.maximum(Hs[:, 2], 0.0)[None]
    vdh = np.maximum(vdh_raw, 0.0)
    k = r * r / 2.0
    nv = np.maximum(ndv, 0.0)[:, None]
    G = (ndl / (ndl * (1.0 - k) + k)) * (nv / (nv * (1.0 - k) + k))
    with np.errstate(divide="ignore", invalid="ignore"):
        gvis = np.where(ndl > 0.0, G * vdh / (ndh * nv), 0.0)
    fc = (1.0 - vdh) ** 5
    A = np.sum((1.0 - fc) * gvis, axis=1) / samples
    B = np.sum(fc * gvis, axis=1) / samples
    return _unorm16(np.stack([A, B], -1))


def vtk_lut_rows(rows, *, size: int = 512, samples: int = 1024) -> np.ndarray:
    """Rows (len(rows), size, 2) of VTK's BRDF table (scale A, bias B), as stored (RG16).

    Row j is roughness (j + 0.5)/size, column i is NdV = (i + 0.5)/size.
    Only the rows a render needs are computed (and cached).
    Examples
    --------
    >>> rows = vtk_lut_rows([0, 7], size=8, samples=64)
    >>> rows.shape, bool((rows.sum(-1) <= 1 + 1e-6).all())   # A + B = E <= 1
    ((2, 8, 2), True)
    >>> bool(rows[0, -1, 0] > 0.99)   # smooth (r = 1/16) and head-on: nearly all of F0's scale
    True
    """
    return np.stack([_lut_row(int(j), int(size), int(samples)) for j in rows])


def vtk_brdf_lut(*, size: int = 512, samples: int = 1024) -> np.ndarray:
    """VTK's whole BRDF table (size, size, 2): [roughness row, NdV column, (A, B)].

    The full 512² x 1024 table takes minutes in NumPy; figures use smaller sizes.
    Examples
    --------
    >>> t = vtk_brdf_lut(size=8, samples=64)
    >>> t.shape, bool(np.allclose(t[[0, 7]], vtk_lut_rows([0, 7], size=8, samples=64)))   # its rows
    ((8, 8, 2), True)
    """
    return vtk_lut_rows(range(size), size=size, samples=samples)


def vtk_lut_lookup(ndv, roughness, *, size: int = 512, samples: int = 1024) -> np.ndarray:
    """Bilinear, clamp-to-edge (A, B) at (NdV, roughness), as ``texture(brdfTex, ...)``.

    ``ndv`` is an array (...); ``roughness`` a scalar (one material).
    Examples
    --------
    >>> ab = vtk_lut_lookup(np.array([0.99]), 0.1, size=8, samples=64)
    >>> ab.shape, bool(ab[0, 0] > 0.99)   # smooth and head-on: A near 1
    ((1, 2), True)
    """
    ndv = np.asarray(ndv, dtype=np.float64)
    y = float(roughness) * size - 0.5
    j0 = int(math.floor(y))
    fy = y - j0
    ja, jb = min(max(j0, 0), size - 1), min(max(j0 + 1, 0), size - 1)
    rows = vtk_lut_rows((ja, jb), size=size, samples=samples)            # (2, size, 2)
    x = ndv * size - 0.5
    i0 = np.floor(x)
    fx = (x - i0)[..., None]
    ia = np.clip(i0, 0, size - 1).astype(np.int64)
    ib = np.clip(i0 + 1, 0, size - 1).astype(np.int64)
    top = rows[0][ia] * (1 - fx) + rows[0][ib] * fx
    bot = rows[1][ia] * (1 - fx) + rows[1][ib] * fx
    return top * (1 - fy) + bot * fy


# ----------------------------------------------------------------------------- SH irradiance

def vtk_sh9(L) -> np.ndarray:
    """vtkSphericalHarmonics: 9 coefficients per channel (3, 9) of a top-first map, float32.

    ``L`` is the equirectangular radiance (H, W, 3) in the pbrviz convention
    (row 0 = up); VTK reads it bottom-first (row i from the bottom at
    theta = (i + 0.5)/H pi, direction y = -cos theta), which is the same sphere.
    Examples
    --------
    >>> L = np.ones((8, 16, 3), np.float32)   # radiance 1 everywhere
    >>> sh = vtk_sh9(L)
    >>> sh.shape, round(float(sh[0, 0]), 4), round(float(2 * np.sqrt(np.pi)), 4)   # Y00 x 4 pi
    ((3, 9), 3.5449, 3.5449)
    """
    L = np.asarray(L, dtype=np.float64)
    H, W = L.shape[:2]
    Lb = L[::-1]                                       # VTK's image rows, bottom first
    theta = (np.arange(H) + 0.5) / H * np.pi
    phi = ((np.arange(W) + 0.5) / W * 2.0 - 1.0) * np.pi
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    n = np.stack(np.broadcast_arrays(st * np.cos(phi)[None], -ct, st * np.sin(phi)[None]), -1)
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    one = np.ones_like(x)
    basis = np.stack([0.282095 * one, -0.488603 * y, 0.488603 * z, -0.488603 * x,
                      1.092548 * x * y, -1.092548 * y * z, 0.315392 * (3.0 * z * z - 1.0),
                      -1.092548 * x * z, 0.546274 * (x * x - y * y)], -1)   # (H, W, 9)
    w = (2.0 * np.pi * np.pi / (W * H)) * np.broadcast_to(st, (H, W))
    coeff = np.einsum("hw,hwk,hwc->ck", w, basis, Lb)
    coeff *= 4.0 * np.pi / w.sum()
    return coeff.astype(np.float32)


_SH_UNIFORM = np.array([0.282095, -0.488603 * (2.0 / 3.0), 0.488603 * (2.0 / 3.0),
                        -0.488603 * (2.0 / 3.0), 1.092548 * 0.25, -1.092548 * 0.25,
                        0.315392 * 0.25, -1.092548 * 0.25, 0.546274 * 0.25], dtype=np.float32)


def vtk_sh_uniforms(sh) -> np.ndarray:
    """The shRed/shGreen/shBlue uniforms (3, 9): coefficients x basis constant x A_l/pi (float32).

    Examples
    --------
    >>> L = np.ones((8, 16, 3), np.float32)   # radiance 1 everywhere
    >>> u = vtk_sh_uniforms(vtk_sh9(L))
    >>> u.shape, u.dtype.name, bool(abs(u[0, 0] - 1.0) < 0.02)   # L = 1: E / pi = 1, all in band 0
    ((3, 9), 'float32', True)
    """
    return (np.asarray(sh, dtype=np.float32) * _SH_UNIFORM[None]).astype(np.float32)


def vtk_sh_irradiance(uniforms, n) -> np.ndarray:
    """The fragment shader's ComputeSH at world normals n (..., 3): E(n)/pi (..., 3), >= 0.

    Examples
    --------
    >>> L = np.ones((8, 16, 3), np.float32)   # radiance 1 everywhere
    >>> e = vtk_sh_irradiance(vtk_sh_uniforms(vtk_sh9(L)), np.array([[0.0, 1.0, 0.0]]))
    >>> bool(abs(e[0, 0] - 1.0) < 0.02)   # L = 1: E / pi = 1 (up to the 8-row quadrature)
    True
    """
    u = np.asarray(uniforms, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    x, y, z = n[..., 0], n[..., 1], n[..., 2]
    one = np.ones_like(x)
    b = np.stack([one, y, z, x, x * y, y * z, 3.0 * z * z - 1.0, x * z, x * x - y * y], -1)
    return np.maximum(b @ u.T, 0.0)
