"""Triangle meshes for scenes: file loading (trimesh), smooth normals, transforms.

A scene mesh is three arrays: ``vertices`` (N, 3) float64, ``faces`` (M, 3)
int64 (counter-clockwise seen from the side the normals point to) and
``normals`` (N, 3) float64 unit vectors. Files are read with trimesh
(OBJ, PLY, STL, OFF, glTF/GLB ...), forced into one triangulated mesh with
duplicate vertices merged; normals are always recomputed here as the
**area-weighted** mean of the incident face normals (the sum of the faces'
cross products), so a mesh shades smoothly whatever the file stored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["smooth_normals", "load_mesh_file", "transform_mesh", "normalize_rows"]


def normalize_rows(v, *, fallback=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Unit rows of ``v``; rows of length 0 (or not finite) become ``fallback``.

    Examples
    --------
    >>> normalize_rows([[3.0, 0.0, 4.0], [0.0, 0.0, 0.0]]).tolist()
    [[0.6, 0.0, 0.8], [0.0, 0.0, 1.0]]
    """
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = np.isfinite(n) & (n > 0.0)
    # a vertex used by no face, or only by zero-area faces, has no normal: give it a fixed one
    return np.where(ok, v / np.where(ok, n, 1.0), np.asarray(fallback, dtype=np.float64))


def smooth_normals(vertices, faces) -> np.ndarray:
    """Area-weighted per-vertex unit normals of a triangle mesh.

    Parameters
    ----------
    vertices : (N, 3) array_like
    faces : (M, 3) array_like of int

    Returns
    -------
    (N, 3) float64
        Sum of the incident faces' (b - a) x (c - a), normalised.

    Examples
    --------
    >>> v = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    >>> smooth_normals(v, [[0, 1, 2]]).tolist()
    [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    fn = np.cross(b - a, c - a)  # length = twice the face area: the area weighting
    acc = np.zeros_like(v)
    for j in range(3):
        np.add.at(acc, f[:, j], fn)
    return normalize_rows(acc)


def transform_mesh(vertices, normals, *, scale=1.0, translate=(0.0, 0.0, 0.0)):
    """``vertices * scale + translate``, with normals transformed by the inverse transpose.

    Parameters
    ----------
    scale : float or (3,) floats, each > 0
    translate : (3,) floats

    Examples
    --------
    >>> v, n = transform_mesh([[1.0, 1.0, 0.0]], [[0.6, 0.8, 0.0]], scale=(2, 1, 1),
    ...                       translate=(0, 0, 5))
    >>> v.tolist(), n.round(3).tolist()
    ([[2.0, 1.0, 5.0]], [[0.351, 0.936, 0.0]])
    """
    s = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
    v = np.asarray(vertices, dtype=np.float64) * s + np.asarray(translate, dtype=np.float64)
    n = normalize_rows(np.asarray(normals, dtype=np.float64) / s)  # inverse transpose of diag(s)
    return v, n


def load_mesh_file(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a mesh file with trimesh into (vertices, faces, normals).

    Parameters
    ----------
    path : str or Path
        Any format trimesh reads (OBJ, PLY, STL, OFF, glTF/GLB, ...); a file
        holding several meshes (a glTF scene) is flattened into one with
        its node transforms applied.

    Returns
    -------
    vertices (N, 3) float64, faces (M, 3) int64, normals (N, 3) float64

    Raises
    ------
    FileNotFoundError
        When there is no file at ``path``.
    ValueError
        When trimesh cannot read it or it holds no triangles.

    Examples
    --------
    >>> import tempfile, os, trimesh
    >>> p = os.path.join(tempfile.mkdtemp(), "box.stl")
    >>> _ = trimesh.creation.box().export(p)
    >>> v, f, n = load_mesh_file(p)
    >>> v.shape, f.shape          # STL's 36 corner copies merged into 8 vertices
    ((8, 3), (12, 3))
    """
    import trimesh  # lazy: keeps `import pbrviz` cheap

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no mesh file at {path}")
    try:
        tm = trimesh.load(str(path), force="mesh", process=True)
    except Exception as e:  # trimesh raises many types for unreadable files
        raise ValueError(f"trimesh could not read {path}: {e}") from None
    faces = np.asarray(getattr(tm, "faces", np.zeros((0, 3))), dtype=np.int64)
    if faces.ndim != 2 or faces.shape[0] == 0:
        raise ValueError(f"{path} holds no triangles")
    tm.remove_unreferenced_vertices()
    vertices = np.asarray(tm.vertices, dtype=np.float64)
    faces = np.asarray(tm.faces, dtype=np.int64)
    if not np.all(np.isfinite(vertices)):
        raise ValueError(f"{path} has vertices that are not finite numbers")
    return vertices, faces, smooth_normals(vertices, faces)
