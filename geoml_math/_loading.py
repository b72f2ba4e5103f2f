"""A surface read from a file, whatever its format: what ``check`` and
``clean`` read, and :func:`geoml_math.validate.validate_file`.

DXF files go through :func:`geoml_math.adapters._dxf.read_dxf` (its layer,
entity type and handle per face kept); OBJ, PLY, STL and OFF through
:func:`geoml_math.adapters._files.read_mesh`.  :func:`layer_meshes` splits a
DXF surface into its layers.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from geoml_math.adapters._dxf_entities import MAX_INSERT_DEPTH, MAX_INSERTED

__all__ = ["Loaded", "load_surface", "layer_meshes", "layer_names"]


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
        self, path, fmt, points, triangles, layers, entities, counts, version=None
    ):
        self.path = path
        self.dxf_version = version
        self.format = fmt
        self.points = points
        self.triangles = triangles
        self.layers = layers
        self.entities = entities
        self.entity_counts = counts


def entity_counts(mesh) -> dict:
    """{type: {entities, faces}} of a DxfMesh, types in file order."""
    counts = {}
    for kind in dict.fromkeys(mesh.entity_types.tolist()):  # file order
        mine = mesh.entity_types == kind
        handles = mesh.handles[mine]
        named = np.unique(handles[handles != ""]).size
        counts[kind] = {
            "entities": int(named + (handles == "").sum()),
            "faces": int(mine.sum()),
        }
    return counts


def load_surface(
    path,
    *,
    layers=None,
    progress=None,
    max_insert_depth=MAX_INSERT_DEPTH,
    max_inserted=MAX_INSERTED,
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


def layer_names(layers: np.ndarray):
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


def layer_meshes(loaded: Loaded):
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
    names, of = layer_names(loaded.layers)
    order = np.argsort(of, kind="stable")
    bounds = np.searchsorted(of[order], np.arange(names.size + 1))
    for k, name in enumerate(names):
        tri = loaded.triangles[order[bounds[k] : bounds[k + 1]]]
        used, local = np.unique(tri, return_inverse=True)
        yield str(name), loaded.points[used], local.reshape(-1, 3)
