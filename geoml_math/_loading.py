"""A surface read from a file, whatever its format: what ``check`` and
``clean`` read, and :func:`geoml_math.validate.validate_file`.

DXF files go through :func:`geoml_math.adapters._dxf.read_dxf` (its layer,
entity type and handle per face kept); OBJ, PLY, STL and OFF through
:func:`geoml_math.adapters._files.read_mesh`.  :func:`layer_meshes` splits a
DXF surface into its layers.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from geoml_math._typing import ArrayLike, ProgressCallback
from geoml_math.adapters._dxf_entities import MAX_INSERT_DEPTH, MAX_INSERTED

__all__ = [
    "Loaded",
    "load_surface",
    "LayerArrays",
    "layer_arrays",
    "layer_meshes",
    "layer_names",
]


class Loaded:
    """A mesh read from a file, whatever its format.

    Attributes
    ----------
    path : pathlib.Path
        The file read.
    format : str
        ``"dxf"``, ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``.
    points : (n, 3) ndarray of float64
        The file's vertices, in its order.
    triangles : (m, 3) ndarray of int64
        Indices into ``points``.
    layers : (m,) ndarray of str or None
        The layer of each triangle (DXF only).
    entities : (m,) ndarray of str or None
        The entity type of each triangle (DXF only).
    entity_counts : dict or None
        ``{type: {"entities": e, "faces": f}}`` in file order (DXF only).
    dxf_version : str or None
        The DXF version read (``$ACADVER``), None for other formats.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        fmt: str,
        points: np.ndarray,
        triangles: np.ndarray,
        layers: np.ndarray | None,
        entities: np.ndarray | None,
        counts: dict[str, dict[str, int]] | None,
        version: str | None = None,
    ) -> None:
        self.path = path
        self.dxf_version = version
        self.format = fmt
        self.points = points
        self.triangles = triangles
        self.layers = layers
        self.entities = entities
        self.entity_counts = counts


def entity_counts(mesh: Any) -> dict[str, dict[str, int]]:
    """{type: {entities, faces}} of a DxfMesh, types in file order."""
    counts = {}
    for kind in dict.fromkeys(mesh.entity_types.tolist()):  # file order
        mine = mesh.entity_types == kind
        handles = mesh.handles[mine]
        named = len(set(handles[handles != ""].tolist()))  # cheaper than unique
        counts[kind] = {
            "entities": int(named + (handles == "").sum()),
            "faces": int(mine.sum()),
        }
    return counts


def load_surface(
    path: str | os.PathLike[str],
    *,
    layers: str | Sequence[str] | None = None,
    progress: ProgressCallback | None = None,
    max_insert_depth: int = MAX_INSERT_DEPTH,
    max_inserted: int = MAX_INSERTED,
) -> Loaded:
    """Read a surface from a DXF, OBJ, PLY, STL or OFF file (by its suffix).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    layers : str or sequence of str, optional
        DXF only: read these layers only (as :func:`read_dxf`).
    progress : callable, optional
        ``progress(stage, done, total)``, handed to :func:`read_dxf`.
    max_insert_depth, max_inserted : int
        DXF only: :func:`read_dxf`'s bounds on INSERTs.

    Returns
    -------
    Loaded
        The points, triangles and, for DXF, the layer and entity type of
        each triangle, the entity counts and the version.

    Raises
    ------
    ValueError
        If the file cannot be read (the reader's message), or ``layers`` is
        given for a file that is not DXF.
    """
    from geoml_math.adapters._files import mesh_format

    path = Path(path)
    fmt = mesh_format(path)
    if fmt == "dxf":
        from geoml_math.adapters._dxf import read_dxf

        mesh = read_dxf(
            path,
            layers=layers,
            progress=progress,
            max_insert_depth=max_insert_depth,
            max_inserted=max_inserted,
        )
        return Loaded(
            path,
            fmt,
            mesh.points,
            mesh.triangles,
            mesh.triangle_layers,
            mesh.triangle_entity_types,
            entity_counts(mesh),
            version=mesh.dxf_version,
        )
    if layers:
        raise ValueError(f"{path}: --layer applies to DXF files only")
    from geoml_math.adapters._files import read_mesh

    points, triangles = read_mesh(path)
    return Loaded(path, fmt, points, triangles, None, None, None)


def layer_names(layers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(names, layer of each triangle): the layers in order of their first
    triangle, and each triangle's number among them.

    Examples
    --------
    >>> names, of = layer_names(np.array(["b", "a", "b"]))
    >>> names.tolist(), of.tolist()
    (['b', 'a'], [0, 1, 0])
    """
    names, first, inverse = np.unique(layers, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty(order.size, dtype=np.int64)
    rank[order] = np.arange(order.size, dtype=np.int64)
    return names[order], rank[inverse.reshape(-1)]


class LayerArrays(NamedTuple):
    """Every layer of a surface, each compacted, one after another."""

    #: (L,) str: the layers, in order of their first triangle.
    names: np.ndarray
    #: (p, 3) float64: each layer's points (those its triangles use, in the
    #: file's order), layer after layer.
    points: np.ndarray
    #: (m, 3) int64: each layer's triangles (in file order), layer after
    #: layer, indexing ``points`` (each its own layer's).
    triangles: np.ndarray
    #: (L + 1,) int64: layer ``k``'s points start at ``point_starts[k]``.
    point_starts: np.ndarray
    #: (L + 1,) int64: its triangles at ``tri_starts[k]``.
    tri_starts: np.ndarray


def layer_arrays(
    points: np.ndarray, triangles: np.ndarray, layers: ArrayLike
) -> LayerArrays:
    """The layers of a surface, each compacted, in two arrays.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
    triangles : (m, 3) ndarray of int64
        Indices into ``points``.
    layers : (m,) array_like
        The layer of each triangle (names, or any sortable labels).

    Returns
    -------
    LayerArrays
        Each layer's points (those its triangles use, in the given order)
        and triangles (in the given order, indexing them), layer after
        layer in order of their first triangle.

    Examples
    --------
    >>> pts = np.arange(12.0).reshape(4, 3)
    >>> out = layer_arrays(pts, np.array([[1, 2, 3], [0, 1, 2]]), np.array(["b", "a"]))
    >>> out.triangles.tolist(), out.point_starts.tolist()
    ([[0, 1, 2], [3, 4, 5]], [0, 3, 6])
    """
    names, of = layer_names(np.asarray(layers))
    order = np.argsort(of, kind="stable")
    tri = np.asarray(triangles, dtype=np.int64)[order]
    layer = of[order]
    n = max(int(points.shape[0]), 1)
    # One key per (layer, vertex) corner: each layer's vertices compacted in
    # file order, the layers one after another.
    key = layer[:, None] * n + tri
    used, local = np.unique(key, return_inverse=True)
    tri_starts = np.searchsorted(layer, np.arange(names.size + 1))
    point_starts = np.searchsorted(used // n, np.arange(names.size + 1))
    return LayerArrays(
        names,
        points[used % n],
        local.reshape(-1, 3).astype(np.int64, copy=False),
        point_starts.astype(np.int64),
        tri_starts.astype(np.int64),
    )


def layer_meshes(loaded: Loaded) -> Iterator[tuple[str, np.ndarray, np.ndarray]]:
    """(layer, points, triangles) per layer, vertices compacted, file order.

    Each layer's points are those its triangles use, in the file's order,
    and its triangles (in file order) index them.

    Examples
    --------
    >>> pts = np.arange(12.0).reshape(4, 3)
    >>> m = Loaded("x.dxf", "dxf", pts, np.array([[1, 2, 3], [0, 1, 2]]),
    ...            np.array(["b", "a"]), None, None)
    >>> [(n, p[:, 0].tolist(), t.tolist()) for n, p, t in layer_meshes(m)]
    [('b', [3.0, 6.0, 9.0], [[0, 1, 2]]), ('a', [0.0, 3.0, 6.0], [[0, 1, 2]])]
    """
    assert loaded.layers is not None, "layer_meshes needs a DXF's layers"
    found = layer_arrays(loaded.points, loaded.triangles, loaded.layers)
    ps, ts = found.point_starts, found.tri_starts
    for k, name in enumerate(found.names):
        pts = found.points[ps[k] : ps[k + 1]]
        yield str(name), pts, found.triangles[ts[k] : ts[k + 1]] - ps[k]
