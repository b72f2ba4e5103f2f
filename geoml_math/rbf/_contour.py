"""The zero level set of a field over a grid, as a mesh (or lines in 2-D).

The grid's axes are checked once here, marching cubes runs on the whole grid
(:func:`contour_in_one_piece`) or block by block
(:func:`geoml_math.rbf._chunked.chunked_contour`), and both finish the mesh
with :func:`finish_contour`: wound along the field's gradient, cleaned, its
normals the field's unit gradients.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from geoml_math._grid import mean_step, uneven_step
from geoml_math._validation import as_vector

__all__ = [
    "MAX_CONTOUR_NODES",
    "check_node_budget",
    "Contour",
    "contour_in_one_piece",
    "empty_contour",
    "finish_contour",
    "grid_axes",
    "weld_exact",
]


class Contour(NamedTuple):
    """The zero level set of a HermiteRBF over a grid.

    points : (v, 3) ndarray of float64, in the caller's coordinates.
    triangles : (t, 3) ndarray of int64, wound so that each triangle's normal
        (right-hand rule) points toward increasing field.
    normals : (v, 3) ndarray of float64, the field's unit gradient at the points.
    closed : bool, True when no edge is open (a solid), else a surface.
    name : str, the variable's name.
    """

    points: NDArray[np.float64]
    triangles: NDArray[np.int64]
    normals: NDArray[np.float64]
    closed: bool
    name: str


#: The most grid nodes a contour evaluates the field at unless asked for
#: more (``max_nodes=``): a 512**3 grid, 134 million evaluations; in 2-D,
#: done in one piece, about 40 bytes a node (5 GB).
MAX_CONTOUR_NODES = 2**27


def check_node_budget(axes, max_nodes):
    """The number of nodes of ``axes``, refused beyond ``max_nodes``."""
    from geoml_math._validation import as_int

    max_nodes = as_int(max_nodes, "max_nodes", minimum=1)
    nodes = 1
    for a in axes:
        nodes *= int(a.size)  # Python ints: no overflow
    if nodes > max_nodes:
        shape = " x ".join(str(a.size) for a in axes)
        raise ValueError(
            f"grid has {nodes:,} nodes ({shape}), above the budget of "
            f"{max_nodes:,} field evaluations: use a coarser grid, or pass "
            f"max_nodes={nodes} (or more) to ask for it"
        )
    return nodes


def grid_axes(grid, d=3):
    """The ``d`` axes of a contour grid, each increasing and evenly spaced."""
    axes = getattr(grid, "grid", grid)
    if isinstance(axes, (str, bytes)) or not hasattr(axes, "__len__"):
        raise TypeError("grid must be a sequence of 1-D axes or have .grid")
    if len(axes) != d:
        raise ValueError(f"grid must have {d} axes for {d}-D points, got {len(axes)}")
    out = []
    for i, a in enumerate(axes):
        a = as_vector(a, f"grid axis {i}")
        if a.size < 2:
            raise ValueError(f"grid axis {i} needs at least 2 nodes, got {a.size}")
        if not mean_step(a) > 0 or uneven_step(a) is not None:
            raise ValueError(f"grid axis {i} must be increasing and evenly spaced")
        out.append(a)
    return out


def weld_exact(points, triangles, *, stable=False):
    """Merge bitwise-equal vertices: no tolerance, nothing else merged.

    Parameters
    ----------
    points : (v, 3) ndarray of float64
    triangles : (t, 3) ndarray of int64, indices into points
    stable : bool
        Keep the vertices in the order of their first appearance, so a mesh
        without repeats comes back unchanged; by default they come back sorted
        (``np.unique``'s order).

    Returns
    -------
    points : (u, 3) ndarray, each distinct row once
    triangles : (t, 3) ndarray of int64, re-indexed
    """
    unique, first, inverse = np.unique(
        points, axis=0, return_index=True, return_inverse=True
    )
    inverse = inverse.reshape(-1)
    if stable:
        order = np.argsort(first, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        unique = unique[order]
        inverse = rank[inverse]
    return unique, inverse[triangles]


def empty_contour(name):
    """The Contour of a field that does not reach zero over the grid."""
    empty = np.zeros((0, 3))
    return Contour(empty, np.zeros((0, 3), np.int64), empty, False, name)


def finish_contour(pts, tri, gradient, name):
    """A marching-cubes mesh as a Contour: wound, cleaned, with unit normals.

    ``pts`` (v, 3) in the caller's coordinates, welded exactly; ``tri`` (t, 3)
    as marching cubes wound them; ``gradient(x) -> (q, 3)`` the field's.
    Triangles are turned so that their normals (right-hand rule) point along
    increasing field, then :func:`~geoml_math.geometry.drop_degenerate_faces`
    and :func:`~geoml_math.geometry.split_touching_edges` run.
    """
    from geoml_math.geometry import (
        drop_degenerate_faces,
        open_edges,
        split_touching_edges,
    )

    # orient: normals (right-hand rule) along increasing field; marching
    # cubes winds every face (of every block) alike, so a sample decides
    sample = tri[:: max(1, len(tri) // 1000)]
    e = np.cross(
        pts[sample[:, 1]] - pts[sample[:, 0]], pts[sample[:, 2]] - pts[sample[:, 0]]
    )
    g = np.asarray(gradient(pts[sample].mean(axis=1)), dtype=np.float64)
    if np.einsum("ij,ij->", e, g) < 0:
        tri = tri[:, ::-1].copy()
    pts, tri = drop_degenerate_faces(pts, tri)
    pts, tri = split_touching_edges(pts, tri)
    pts = np.asarray(pts, dtype=np.float64)
    tri = np.asarray(tri, dtype=np.int64)
    closed = bool(open_edges(pts, tri) == 0) if len(tri) else False
    grad = np.asarray(gradient(pts), dtype=np.float64) if len(pts) else np.zeros((0, 3))
    norm = np.linalg.norm(grad, axis=1, keepdims=True)
    normals = np.divide(grad, norm, out=np.zeros_like(grad), where=norm > 0)
    return Contour(pts, tri, normals, closed, name)


def contour_in_one_piece(evaluate, gradient, axes, name):
    """The zero level set over the whole grid at once (see HermiteRBF.contour).

    ``evaluate(x) -> (q,)`` and ``gradient(x) -> (q, d)`` the field's,
    ``axes`` checked by :func:`grid_axes`. A Contour in 3-D, the (k, 2) lines
    of ``skimage.measure.find_contours`` in caller coordinates in 2-D.
    """
    mesh = np.meshgrid(*axes, indexing="ij")
    nodes = np.stack([m.reshape(-1) for m in mesh], axis=1)
    vol = evaluate(nodes).reshape(mesh[0].shape)
    steps = [float(mean_step(a)) for a in axes]
    origin = np.array([a[0] for a in axes])
    from geoml_math.adapters._marching import find_contours, marching_cubes

    feature = "HermiteRBF.contour"
    if len(axes) == 2:
        lines = find_contours(vol, feature=feature)
        return [origin + line * np.array(steps) for line in lines]
    if not (vol.min() < 0.0 < vol.max()):
        return empty_contour(name)
    verts, faces = marching_cubes(vol, spacing=steps, feature=feature)
    # marching cubes repeats a vertex wherever the surface passes through
    # a grid node; merge the bitwise-equal copies, as the chunked path does
    verts, tri = weld_exact(verts, faces, stable=True)
    return finish_contour(verts + origin, tri, gradient, name)
