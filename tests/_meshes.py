"""Constructed meshes with known answers, shared by the tests.

Every builder returns fresh ``(points, triangles)`` arrays (float64, int64)
wound outward (positive signed volume) unless its name says otherwise.
"""

from __future__ import annotations

import numpy as np

# Unit cube corners in VTK hexahedron order and its 12 outward triangles.
_CUBE_CORNERS = np.array(
    [
        [0, 0, 0],
        [1, 0, 0],
        [1, 1, 0],
        [0, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [1, 1, 1],
        [0, 1, 1],
    ],
    dtype=float,
)
_CUBE_TRIANGLES = np.array(
    [
        [0, 2, 1], [0, 3, 2],  # bottom, z = 0, normal -z
        [4, 5, 6], [4, 6, 7],  # top, z = 1, normal +z
        [0, 1, 5], [0, 5, 4],  # front, y = 0, normal -y
        [2, 3, 7], [2, 7, 6],  # back, y = 1, normal +y
        [1, 2, 6], [1, 6, 5],  # right, x = 1, normal +x
        [3, 0, 4], [3, 4, 7],  # left, x = 0, normal -x
    ],
    dtype=np.int64,
)  # fmt: skip


def box(lo=(0.0, 0.0, 0.0), hi=(1.0, 1.0, 1.0)):
    """A closed axis-aligned box, 8 vertices and 12 outward triangles."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    return lo + _CUBE_CORNERS * (hi - lo), _CUBE_TRIANGLES.copy()


def soup(points, triangles):
    """The same triangles with every corner its own vertex (unwelded)."""
    points = np.asarray(points, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    return points[triangles.reshape(-1)].copy(), np.arange(
        triangles.size, dtype=np.int64
    ).reshape(-1, 3)


def icosphere(subdivisions=2, radius=1.0, centre=(0.0, 0.0, 0.0)):
    """A closed outward sphere mesh (trimesh's icosphere)."""
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return (
        np.asarray(m.vertices, dtype=float) + np.asarray(centre, dtype=float),
        np.asarray(m.faces, dtype=np.int64),
    )


def grid_sheet(nx=5, ny=4, z=None):
    """A single-valued sheet over [0, nx-1] x [0, ny-1], wound upward (+z)."""
    x, y = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    x, y = x.ravel(), y.ravel()
    zz = np.zeros_like(x) if z is None else z(x, y)
    points = np.column_stack([x, y, zz])
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    triangles = np.concatenate(
        [np.column_stack([a, b, c]), np.column_stack([a, c, d])]
    ).astype(np.int64)
    return points, triangles


def read_only(*arrays):
    """Copies of the arrays with the write flag cleared."""
    out = []
    for a in arrays:
        a = np.array(a)
        a.setflags(write=False)
        out.append(a)
    return out if len(out) > 1 else out[0]


def load_fixture(path):
    """A mesh file's (points, triangles): DXF through read_dxf, the rest read_mesh."""
    from geoml_math.adapters import read_dxf, read_mesh

    if path.suffix.lower() == ".dxf":
        mesh = read_dxf(path)
        return mesh.points, mesh.triangles
    return read_mesh(path)
