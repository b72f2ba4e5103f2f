"""DXF wireframes through ezdxf: mesh entities in, triangles out and back.

Read: 3DFACE (three or four corners; a fourth corner equal to the third makes
a triangle; invisible-edge flags change nothing), MESH (faces of any length),
POLYFACE and POLYMESH (POLYLINE entities), from modelspace, optionally only
some layers; INSERTs are expanded into the mesh entities of their blocks by
default (MINSERT rows and columns too), up to ``max_insert_depth`` blocks
deep and ``max_inserted`` faces, a block inserting itself refused.
An ASCII file is read first by the vectorised reader of :mod:`._dxf_fast`,
which declines what it does not handle (INSERTs of blocks holding more than
mesh entities among it); ezdxf reads the rest, with the same answer.  The
points are the file's own vertices in the file's own order: each 3DFACE
contributes its corners, in order, none merged; a MESH, POLYFACE or POLYMESH
its vertex list.  Faces are split into triangles as a fan from their first
corner, ``(f0, fk, fk+1)``, exactly as ``geoml_math.geometry.fan_triangulation``
does.  On the ezdxf path the file is checked and parsed in :mod:`._dxf_raw`,
its entities read one kind at a time and gathered in :mod:`._dxf_entities`.
A handle ezdxf makes up for an entity the file gives none is read as ``""``.

Write: triangles as 3DFACE, MESH or POLYFACE entities, one entity per layer
for MESH and POLYFACE, formatted in :mod:`._dxf_write`, to a temporary file
beside the destination that is then renamed over it.

A file that is empty, not DXF, truncated (no EOF marker), or holds no mesh
entity, a value that is not a number, a non-finite corner, a face indexing a
vertex the entity does not hold, a MESH whose vertex count disagrees with
the vertices it lists or whose face-size tag claims more corners than
follow, is refused with a ValueError naming the file and the problem.
"""

from __future__ import annotations

import os
import re
from collections import Counter
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any, NamedTuple, overload

import numpy as np

from geoml_math._numeric import INDEX
from geoml_math._triangles import fan_faces, fan_rows
from geoml_math._typing import ArrayLike, MeshLike, PathArg, ProgressCallback
from geoml_math._validation import check_choice

from ._convert import mesh_pair
from ._dxf_entities import MAX_INSERT_DEPTH, MAX_INSERTED, gather_meshes
from ._dxf_fast import file_handles, read_tags
from ._dxf_raw import parse_dxf, sniff_dxf
from ._dxf_tags import scan_tags
from ._dxf_write import (
    check_layer_names,
    check_version,
    entities,
    handles_needed,
    skeleton,
)
from ._paths import atomic_output, checked_input, checked_path

__all__ = [
    "DxfMesh",
    "Faces",
    "MESH_ENTITIES",
    "WRITE_ENTITIES",
    "read_dxf",
    "write_dxf",
    "fan",
]

#: Entity types read (POLYFACE and POLYMESH are kinds of POLYLINE).
MESH_ENTITIES = ("3DFACE", "MESH", "POLYFACE", "POLYMESH")
#: Entity types written.
WRITE_ENTITIES = ("3dface", "mesh", "polyface")
#: The most vertices a POLYFACE can index (its face records are 16-bit).
POLYFACE_MAX_VERTICES = 32767


class Faces(Sequence[tuple[int, ...]]):
    """Faces of any length, stored flat: ``indices`` cut at ``offsets``.

    Behaves as a sequence of tuples of vertex indices (what
    ``fan_triangulation`` takes) without holding a Python tuple per face.

    Parameters
    ----------
    indices : (k,) array_like of int
        Every face's vertex indices, one face after another.
    offsets : (f + 1,) array_like of int
        Face ``i`` is ``indices[offsets[i]:offsets[i + 1]]``.

    Examples
    --------
    >>> faces = Faces([0, 1, 2, 3, 4, 5, 6], [0, 4, 7])
    >>> len(faces), faces[0], faces[-1]
    (2, (0, 1, 2, 3), (4, 5, 6))
    """

    __slots__ = ("indices", "offsets")

    def __init__(self, indices: ArrayLike, offsets: ArrayLike) -> None:
        self.indices = np.asarray(indices, dtype=INDEX)
        self.offsets = np.asarray(offsets, dtype=INDEX)

    @property
    def sizes(self) -> np.ndarray:
        """(f,) int64 array: the number of corners of each face."""
        return np.diff(self.offsets)

    def __len__(self) -> int:
        return len(self.offsets) - 1

    @overload
    def __getitem__(self, i: int) -> tuple[int, ...]: ...

    @overload
    def __getitem__(self, i: slice) -> list[tuple[int, ...]]: ...

    def __getitem__(self, i: int | slice) -> tuple[int, ...] | list[tuple[int, ...]]:
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        n = len(self)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(f"face {i} out of range for {n} faces")
        return tuple(self.indices[self.offsets[i] : self.offsets[i + 1]].tolist())

    def __iter__(self) -> Iterator[tuple[int, ...]]:
        flat = self.indices.tolist()
        off = self.offsets.tolist()
        for a, b in zip(off[:-1], off[1:]):
            yield tuple(flat[a:b])

    def __repr__(self) -> str:
        return f"Faces({len(self)} faces, {len(self.indices)} corners)"


class DxfMesh(NamedTuple):
    """What :func:`read_dxf` found.

    Attributes
    ----------
    points : (n, 3) ndarray of float64
        The file's vertices in the file's order (3DFACE corners one by one).
    faces : Faces
        ``f`` faces as tuples of indices into ``points``, in file order.
    triangles : (m, 3) ndarray of int64
        The faces split as a fan from their first corner, in face order.
    triangle_face : (m,) ndarray of int64
        The face each triangle came from.
    layers : (f,) ndarray of str
        The layer of each face.
    entity_types : (f,) ndarray of str
        ``"3DFACE"``, ``"MESH"``, ``"POLYFACE"`` or ``"POLYMESH"`` per face.
    handles : (f,) ndarray of str
        The DXF handle of the entity each face came from.
    path : pathlib.Path
        The file read.
    dxf_version : str
        The file's ``$ACADVER`` (``"AC1009"`` is R12, ``"AC1032"`` R2018);
        a file without one is R12, as the DXF reference has it.  Hand it to
        :func:`write_dxf` to write the same version back.
    """

    points: np.ndarray
    faces: Faces
    triangles: np.ndarray
    triangle_face: np.ndarray
    layers: np.ndarray
    entity_types: np.ndarray
    handles: np.ndarray
    path: Path
    dxf_version: str = "AC1009"

    @property
    def triangle_layers(self) -> np.ndarray:
        """(m,) ndarray of str: the layer of each triangle."""
        return self.layers[self.triangle_face]

    @property
    def triangle_entity_types(self) -> np.ndarray:
        """(m,) ndarray of str: the entity type of each triangle."""
        return self.entity_types[self.triangle_face]


def fan(faces: Faces) -> tuple[np.ndarray, np.ndarray]:
    """Split faces into triangles ``(f0, fk, fk+1)``; faces of < 3 give none.

    The fan of ``geoml_math._triangles.fan_rows``, which
    ``geoml_math.geometry.fan_triangulation`` splits faces with too.

    Parameters
    ----------
    faces : Faces
        ``f`` faces.

    Returns
    -------
    triangles : (m, 3) ndarray of int64
    triangle_face : (m,) ndarray of int64
        The face each triangle came from.

    Examples
    --------
    >>> tri, face = fan(Faces([0, 1, 2, 3, 4, 5, 6], [0, 4, 7]))
    >>> tri.tolist(), face.tolist()
    ([[0, 1, 2], [0, 2, 3], [4, 5, 6]], [0, 0, 1])
    """
    sizes = faces.sizes
    face = fan_faces(sizes)
    if face.size == 0:
        return np.zeros((0, 3), dtype=INDEX), face
    rows = fan_rows(sizes) + faces.offsets[0]  # the faces' corners lie in a row
    return faces.indices[rows], face


# --------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------


def _read_bytes(path: Path, progress, chunk: int = 1 << 25) -> bytes:
    """The file's bytes; with ``progress``, read 32 MiB at a time, each
    reported as ``progress("loading", done, size)``."""
    if progress is None:
        return path.read_bytes()
    with open(path, "rb") as f:
        size = os.fstat(f.fileno()).st_size
        buf = bytearray(size)
        view = memoryview(buf)
        done = 0
        progress("loading", 0, size)
        while done < size:
            n = f.readinto(view[done : done + chunk])
            if not n:
                break  # the file shrank while read: what is there is read
            done += n
            progress("loading", done, size)
        rest = f.read()  # or grew
    return bytes(view[:done]) + rest


def read_dxf(
    path: PathArg,
    *,
    layers: str | Sequence[str] | None = None,
    inserts: bool = True,
    progress: ProgressCallback | None = None,
    max_insert_depth: int = MAX_INSERT_DEPTH,
    max_inserted: int = MAX_INSERTED,
) -> DxfMesh:
    """Read the mesh entities of a DXF file.

    Parameters
    ----------
    path : str or os.PathLike
        The DXF file (ASCII or binary).
    layers : str or sequence of str, optional
        Only these layers (matched ignoring case, as CAD programs do).  By
        default every layer.
    inserts : bool
        Expand modelspace INSERTs into the mesh entities of their blocks
        (transformed copies, in place of the INSERT).  Default True.
    progress : callable, optional
        Called as ``progress(stage, done, total)`` while the file is parsed
        (``stage="parsing"``, bytes) and its entities read
        (``stage="entities"``, entities).
    max_insert_depth : int
        The deepest chain of INSERTs followed (default 32); a deeper one is
        a ValueError, never a silent cut.
    max_inserted : int
        The most faces INSERTs may bring in, MINSERT rows and columns
        counted (default 1,000,000), so that a small file cannot expand
        without bound; more is a ValueError, raised before anything is
        expanded.  A 3DFACE counts one face, a MESH its faces, a POLYFACE or
        POLYMESH its VERTEX records (its vertices and faces: a bound on its
        faces).

    Returns
    -------
    mesh : DxfMesh
        ``points`` (n, 3), ``faces`` (f), ``triangles`` (m, 3),
        ``triangle_face`` (m,), and ``layers``, ``entity_types``, ``handles``
        (f,) per face.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is empty, not DXF, truncated, holds no mesh entity (on the
        layers asked for), a value that is not a number where its group code
        asks for one (the line and the text named), a non-finite coordinate,
        a face indexing a vertex its entity does not hold, a MESH whose
        vertex count disagrees with its vertex list or whose face-size tag
        claims more corners than follow, a block that INSERTs itself, or
        INSERTs past ``max_insert_depth`` or ``max_inserted``.  The message
        names the file and the entity.

    See Also
    --------
    write_dxf, geoml_math.geometry.fan_triangulation

    Notes
    -----
    A 3DFACE's fourth corner is dropped only when it equals the third exactly
    (the DXF way of writing a triangle); other repeated corners are kept, so
    the degenerate faces a file holds stay visible to a check.  A POLYMESH
    of ``M x N`` vertices gives the quads ``(i, j), (i, j+1), (i+1, j+1),
    (i+1, j)``, wrapping around where the entity is closed in M or N.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "tri.dxf"
    >>> _ = write_dxf(out, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> mesh = read_dxf(out)
    >>> mesh.points.shape, mesh.triangles.tolist(), mesh.entity_types.tolist()
    ((3, 3), [[0, 1, 2]], ['3DFACE'])
    """
    for name, value in (
        ("max_insert_depth", max_insert_depth),
        ("max_inserted", max_inserted),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{name} must be an integer, got {value!r}")
        if value < 0:
            raise ValueError(f"{name} must be 0 or more, got {value}")
    path = checked_input(path)
    content = _read_bytes(path, progress)
    binary = sniff_dxf(path, content)
    if layers is not None:
        if isinstance(layers, str):
            layers = [layers]
        wanted = {str(name).casefold() for name in layers}
    else:
        wanted = None
    if progress is not None and not binary:
        progress("scanning", 0, len(content))
    tags = None if binary else scan_tags(content)
    if progress is not None and not binary:
        progress("scanning", len(content), len(content))
    if tags is not None:
        fast = read_tags(
            path,
            tags,
            wanted=wanted,
            inserts=inserts,
            progress=progress,
            max_insert_depth=max_insert_depth,
            max_inserted=max_inserted,
        )
        if fast is not None:
            return _mesh(path, *fast, version=_header_version(content))
    doc = parse_dxf(path, content, binary, progress)
    msp = doc.modelspace()
    found, seen = gather_meshes(
        path,
        msp,
        content=content,
        binary=binary,
        wanted=wanted,
        inserts=inserts,
        progress=progress,
        max_insert_depth=max_insert_depth,
        max_inserted=max_inserted,
    )
    if not found.sizes:
        raise _no_mesh(path, msp, seen, None if wanted is None else layers)
    points, indices, offsets = found.finish()
    handles = found.handles
    if tags is not None:  # a handle ezdxf made up is no handle of the file's
        held = file_handles(tags)
        handles = [h if h.upper() in held else "" for h in handles]
    if progress is not None:
        total = len(msp)
        progress("entities", total, total)
    return _mesh(
        path,
        points,
        indices,
        offsets,
        np.asarray(found.layers, dtype=str),
        np.asarray(found.kinds, dtype=str),
        np.asarray(handles, dtype=str),
        version=str(doc.dxfversion),
    )


def _header_version(content: bytes) -> str:
    """An ASCII file's ``$ACADVER`` (the HEADER comes before the entities);
    R12's ``"AC1009"`` where there is none, as ezdxf reads it."""
    end = content.find(b"ENTITIES")
    found = _ACADVER.search(content, 0, end if end > 0 else len(content))
    return found.group(1).decode("ascii") if found else "AC1009"


_ACADVER = re.compile(rb"\$ACADVER[ \t]*\r?\n[ \t]*1[ \t]*\r?\n[ \t]*(AC\d{4})")


def _mesh(path, points, indices, offsets, layers, kinds, handles, *, version):
    faces = Faces(indices, offsets)
    triangles, triangle_face = fan(faces)
    return DxfMesh(
        points=points,
        faces=faces,
        triangles=triangles,
        triangle_face=triangle_face,
        layers=layers,
        entity_types=kinds,
        handles=handles,
        path=path,
        dxf_version=version,
    )


def _no_mesh(path, msp, seen: Counter, layers) -> ValueError:
    """The error for a file with no mesh entity (on ``layers``, if given)."""
    found = ", ".join(f"{c} x {k}" for k, c in seen.items())
    others = Counter(e.dxftype() for e in msp)
    listed = ", ".join(f"{c} x {k}" for k, c in others.most_common(8))
    where = f" on layers {sorted(layers)}" if layers is not None else ""
    return ValueError(
        f"{path}: holds no mesh entity (3DFACE, MESH, POLYFACE or POLYMESH)"
        f"{where}; modelspace has {listed or 'no entities'}"
        + (f"; mesh entities elsewhere: {found}" if found else "")
    )


# --------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------


def _labels(value, m: int, name: str, lower: bool = False):
    """One string or one per triangle, as ``(names, codes)``: the distinct
    names in order of first appearance and each triangle's index among them
    (None for one string: every triangle its first).  NumPy string arrays
    are read without a Python object per triangle."""
    if isinstance(value, str):
        return [value.lower() if lower else value], None
    arr = np.asarray(value)
    if arr.dtype.kind not in "US":
        arr = np.asarray(value, dtype=object)
    if arr.shape != (m,):
        raise ValueError(
            f"{name} must be one string or one per triangle ({m},), got shape "
            f"{arr.shape}"
        )
    if arr.dtype.kind in "US" and m and (arr == arr[0]).all():  # one name
        names, codes = [str(arr[0])], None
    elif arr.dtype.kind in "US":
        uniq, first, codes = np.unique(arr, return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")
        rank = np.empty(len(order), dtype=INDEX)
        rank[order] = np.arange(len(order))
        names, codes = [str(u) for u in uniq[order].tolist()], rank[codes.ravel()]
    else:
        seen: dict[Any, int] = {}
        codes = np.array([seen.setdefault(v, len(seen)) for v in arr.tolist()])
        names = list(seen)
    if lower and codes is None:
        names = [names[0].lower()]
    elif lower:
        names = [str(k).lower() for k in names]
        merged = list(dict.fromkeys(names))
        codes = np.array([merged.index(k) for k in names], dtype=INDEX)[codes]
        names = merged
    return names, codes


def write_dxf(
    path: PathArg,
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    entity: str | Sequence[str] = "3dface",
    layers: str | Sequence[str] = "0",
    source: PathArg | None = None,
    dxfversion: str = "R2013",
) -> Path:
    """Write triangles to a DXF file, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The destination, replaced only once the whole file is written.
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    entity : str or (m,) sequence of str
        ``"3dface"``, ``"mesh"`` or ``"polyface"`` (case ignored), for all the
        triangles or one per triangle.
    layers : str or (m,) sequence of str
        The layer of all the triangles, or of each.
    source : str or os.PathLike, optional
        The file the mesh was read from: writing over it raises ValueError.
    dxfversion : str
        The DXF version written: ``"R12"``, ``"R2000"``, ``"R2004"``,
        ``"R2007"``, ``"R2010"``, ``"R2013"`` or ``"R2018"`` (or its
        ``$ACADVER`` code, ``"AC1009"`` ...).  MESH needs R2000 or later.

    Returns
    -------
    path : pathlib.Path

    Raises
    ------
    ValueError
        For an entity type or DXF version not listed, MESH with R12, a layer
        name that is empty, not a string, holds a control character (a line
        break would inject group codes) or a character DXF forbids, or a
        POLYFACE of more than 32767 vertices.

    Notes
    -----
    The entities are formatted with NumPy and ``repr`` (every coordinate to
    the last bit of its float64), the document around them by ezdxf.
    Triangles are grouped by (layer, entity type) in order of first
    appearance; each 3DFACE triangle is its own entity (the fourth corner
    repeats the third), and each MESH or POLYFACE group is one entity.  When
    there is one group, its MESH or POLYFACE holds every point in order,
    unused ones included, so reading it back returns ``points`` unchanged;
    with several, each holds the points its triangles use, in ascending
    order.  A POLYFACE holds at most 32767 vertices.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "tri.dxf"
    >>> pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]]
    >>> _ = write_dxf(out, pts, [[0, 1, 2]], entity="mesh", layers="ore")
    >>> back = read_dxf(out)
    >>> back.points.shape, back.layers.tolist(), back.entity_types.tolist()
    ((4, 3), ['ore'], ['MESH'])
    """
    points, triangles = mesh_pair(points, triangles)
    m = triangles.shape[0]
    if isinstance(entity, str):
        check_choice(entity.lower(), "entity", WRITE_ENTITIES)
    kind_names, kind_codes = _labels(entity, m, "entity", lower=True)
    for k in kind_names:
        check_choice(k, "entity", WRITE_ENTITIES)
    names, lay_codes = _labels(layers, m, "layers")
    check_layer_names(names)
    version = check_version(dxfversion, set(kind_names))
    if m == 0:
        raise ValueError("triangles is empty: a DXF file needs at least one face")

    if len(names) == 1 and len(kind_names) == 1:  # one group
        first, inverse = np.zeros(1, dtype=INDEX), None
        group_of = [(names[0], kind_names[0])]
    else:
        lay_codes = np.zeros(m, dtype=INDEX) if lay_codes is None else lay_codes
        kind_codes = np.zeros(m, dtype=INDEX) if kind_codes is None else kind_codes
        keys = lay_codes * len(kind_names) + kind_codes
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
        group_of = [
            (names[lay_codes[i]], kind_names[kind_codes[i]]) for i in first.tolist()
        ]
    single = len(first) == 1
    groups = []
    for g in np.argsort(first, kind="stable"):
        layer, kind = group_of[g]
        tris = triangles if single else triangles[np.flatnonzero(inverse == g)]
        if kind == "3dface" or single:
            verts, local = points, tris
        else:
            used, local = np.unique(tris, return_inverse=True)
            verts, local = points[used], local.reshape(-1, 3)
        if kind == "polyface" and verts.shape[0] > POLYFACE_MAX_VERTICES:
            raise ValueError(
                f"a POLYFACE holds at most {POLYFACE_MAX_VERTICES} vertices (its "
                f"face records are 16-bit) but layer {layer!r} needs "
                f"{verts.shape[0]}; write MESH or 3DFACE instead"
            )
        groups.append((kind, verts, local, layer))
    total = sum(handles_needed(k, len(v), len(t)) for k, v, t, _ in groups)
    head, tail, handle, owner, encoding = skeleton(version, names, total)
    r12 = version == "R12"
    with atomic_output(path, source=source) as tmp:
        with open(tmp, "wb") as out:
            out.write(head.encode(encoding, errors="dxfreplace"))
            for kind, verts, local, layer in groups:
                for chunk in entities(
                    kind, verts, local, layer, r12, owner, handle, encoding
                ):
                    out.write(chunk)
                handle += handles_needed(kind, len(verts), len(local))
            out.write(tail.encode(encoding, errors="dxfreplace"))
    return checked_path(path)
