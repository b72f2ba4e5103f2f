"""DXF wireframes through ezdxf: mesh entities in, triangles out and back.

Read: 3DFACE (three or four corners; a fourth corner equal to the third makes
a triangle; invisible-edge flags change nothing), MESH (faces of any length),
POLYFACE and POLYMESH (POLYLINE entities), from modelspace, optionally only
some layers; INSERTs are expanded into the mesh entities of their blocks by
default.  The points are the file's own vertices in the file's own order:
each 3DFACE contributes its corners, in order, none merged; a MESH, POLYFACE
or POLYMESH its vertex list.  Faces are split into triangles as a fan from
their first corner, ``(f0, fk, fk+1)``, exactly as
``geoml_math.geometry.fan_triangulation`` does.

Write: triangles as 3DFACE, MESH or POLYFACE entities, one entity per layer
for MESH and POLYFACE, to a temporary file beside the destination that is
then renamed over it.

A file that is empty, not DXF, truncated (no EOF marker), or holds no mesh
entity, a non-finite corner, a face indexing a vertex the entity does not
hold, or a MESH whose vertex count disagrees with the vertices it lists, is
refused with a ValueError naming the file and the problem.
"""

from __future__ import annotations

import io
import os
import threading
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._validation import as_mesh, check_choice

from ._files import atomic_output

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
_BINARY_SENTINEL = b"AutoCAD Binary DXF\r\n\x1a\x00"


class Faces(Sequence):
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

    def __init__(self, indices, offsets):
        self.indices = np.asarray(indices, dtype=INDEX)
        self.offsets = np.asarray(offsets, dtype=INDEX)

    @property
    def sizes(self) -> np.ndarray:
        """(f,) int64 array: the number of corners of each face."""
        return np.diff(self.offsets)

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        n = len(self)
        if i < 0:
            i += n
        if not 0 <= i < n:
            raise IndexError(f"face {i} out of range for {n} faces")
        return tuple(self.indices[self.offsets[i] : self.offsets[i + 1]].tolist())

    def __iter__(self):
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
    """

    points: np.ndarray
    faces: Faces
    triangles: np.ndarray
    triangle_face: np.ndarray
    layers: np.ndarray
    entity_types: np.ndarray
    handles: np.ndarray
    path: Path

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

    The same fan as ``geoml_math.geometry.fan_triangulation`` (a test checks
    that they agree), kept here because adapters do not import the geometry.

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
    count = np.maximum(sizes - 2, 0)
    face = np.repeat(np.arange(len(sizes), dtype=INDEX), count)
    first_tri = np.cumsum(count) - count
    k = np.arange(face.size, dtype=INDEX) - first_tri[face] + 1
    start = faces.offsets[:-1][face]
    idx = faces.indices
    if face.size == 0:
        return np.zeros((0, 3), dtype=INDEX), face
    tri = np.column_stack([idx[start], idx[start + k], idx[start + k + 1]])
    return tri.astype(INDEX, copy=False), face


# --------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------


def _sniff(path: Path, content: bytes) -> bool:
    """Check ``content`` looks like DXF; return True for binary DXF."""
    if not content.strip():
        raise ValueError(
            f"{path}: the file is empty ({len(content)} bytes), not a DXF file"
        )
    if content.startswith(_BINARY_SENTINEL):
        return True
    head = content[:4096]
    if b"\x00" in head:
        raise ValueError(
            f"{path}: holds binary data and is not a DXF file (neither ASCII DXF "
            "nor AutoCAD binary DXF)"
        )
    lines = head.lstrip().splitlines()
    try:
        code = int(lines[0].strip())
    except (ValueError, IndexError):
        shown = lines[0][:40].decode("latin-1") if lines else ""
        raise ValueError(
            f"{path}: is not a DXF file: it should start with a group code "
            f"(an integer such as 0) but starts with {shown!r}"
        ) from None
    if code not in (0, 999):
        raise ValueError(
            f"{path}: is not a DXF file: the first group code is {code}, "
            "where a DXF file starts with 0 (SECTION) or 999 (a comment)"
        )
    tail = content.rstrip().rsplit(b"\n", 1)[-1].strip()
    if tail != b"EOF":
        raise ValueError(
            f"{path}: is truncated: a DXF file ends with the EOF marker but this "
            f"one ends with {tail[:40].decode('latin-1')!r}"
        )
    return False


def _parse(path: Path, content: bytes, binary: bool, progress):
    """The document in ``content``; ValueError naming ``path`` on failure.

    ezdxf's plain loader first (a third faster), its recovering loader when
    the plain one finds the structure broken.
    """
    import ezdxf
    from ezdxf import recover
    from ezdxf.filemanagement import dxf_file_info
    from ezdxf.lldxf.const import DXFError

    if binary:  # the recovering reader takes ASCII only
        try:
            return ezdxf.readfile(path)
        except (
            DXFError,
            OSError,
            UnicodeDecodeError,
            ValueError,
            OverflowError,
        ) as exc:
            raise ValueError(
                f"{path}: could not be read as binary DXF ({type(exc).__name__}: {exc})"
            ) from None

    stream = io.BytesIO(content)
    stop = threading.Event()
    poller = None
    if progress is not None:
        total = len(content)

        def poll():
            while not stop.wait(0.2):
                progress("parsing", stream.tell(), total)

        poller = threading.Thread(target=poll, daemon=True)
        poller.start()
    # OverflowError: ezdxf stores a MESH's face indices as unsigned integers,
    # and a negative (or beyond 64-bit) index fails there, at load time.
    errors = (
        DXFError,
        UnicodeDecodeError,
        ValueError,
        TypeError,
        IndexError,
        OverflowError,
    )
    try:
        try:
            encoding = dxf_file_info(path).encoding
            text = io.TextIOWrapper(stream, encoding=encoding, errors="surrogateescape")
            return ezdxf.read(text)
        except (*errors, LookupError):
            stream.seek(0)
        try:
            doc, _auditor = recover.read(stream)
        except errors as exc:
            if isinstance(exc, OverflowError):
                _check_mesh_face_indices(path, content)  # names the MESH
            raise ValueError(
                f"{path}: could not be read as DXF ({type(exc).__name__}: {exc})"
            ) from None
        return doc
    finally:
        stop.set()
        if poller is not None:
            poller.join()


def _raw_meshes(content: bytes, *, faces: bool):
    """``(handle, layer, claimed vertex count, vertices listed, faces)`` of
    every MESH entity, read from the raw group codes.

    ezdxf hides two things a MESH's group codes say: the vertex count that
    goes before its vertices (it keeps the vertices only, so a MESH claiming
    more than it holds would pass unnoticed), and face indices it cannot
    store (a negative one fails the whole load, an OverflowError, before
    there is an entity to name).  Codes: ``5`` the handle, ``8`` the layer,
    ``100 AcDbSubDMesh`` the subclass, ``92`` the vertex count then ``10``
    vertices, ``93`` the face list then ``90`` tags, each face's size before
    its indices.  The claimed count is None where there is none; the faces
    are read only when asked for, else None.
    """
    lines = [ln.strip() for ln in content.splitlines()]
    i, n = 0, len(lines) - 1
    while i < n:
        if not (lines[i] == b"0" and lines[i + 1] == b"MESH"):
            i += 2
            continue
        j = i + 2
        handle, layer, in_sub, claim, held, face_list = "", "0", False, None, 0, None
        while j < n and lines[j] != b"0":
            code, value = lines[j], lines[j + 1]
            if code == b"5" and not handle:
                handle = value.decode("latin-1")
            elif code == b"8" and not in_sub:
                layer = value.decode("latin-1")
            elif code == b"100" and value == b"AcDbSubDMesh":
                in_sub = True
            elif in_sub and claim is None and code == b"92":
                claim = int(value)
                k = j + 2
                while k < n and lines[k] == b"10":
                    held += 1
                    k += 6  # 10 x, 20 y, 30 z
                j = k
                continue
            elif faces and in_sub and code == b"93" and face_list is None:
                face_list, j = _raw_faces(lines, j + 2, n)
                continue
            j += 2
        yield handle, layer, claim, held, face_list
        i = j


def _raw_faces(lines: list[bytes], k: int, n: int):
    """A MESH's faces from its ``90`` tags at line ``k``; and the next line."""
    faces, face, left = [], [], 0
    try:
        while k < n and lines[k] == b"90":
            v = int(lines[k + 1])
            if left:
                face.append(v)
                left -= 1
            else:
                if face:
                    faces.append(face)
                face, left = [], v
            k += 2
    except ValueError:  # not an integer: the loader said so
        pass
    if face:
        faces.append(face)
    return faces, k


def _mesh_vertex_claims(content: bytes) -> dict[str, tuple[int, int]]:
    """Per MESH handle, (vertex count the entity claims, vertices it lists)."""
    return {
        handle.upper(): (claim, held)
        for handle, _, claim, held, _ in _raw_meshes(content, faces=False)
        if claim is not None
    }


def _check_mesh_face_indices(path: Path, content: bytes) -> None:
    """ValueError naming the first MESH whose face lists a vertex it lacks.

    For the load ezdxf fails on a negative MESH face index; returns quietly
    when the raw faces show nothing wrong.
    """
    for handle, layer, _, held, faces in _raw_meshes(content, faces=True):
        if faces:
            _check_indices(path, _describe("MESH", handle, layer), faces, held)


def _describe(kind: str, handle: str, layer: str) -> str:
    return f"{kind} #{handle} on layer {layer!r}"


def _entities(msp, inserts: bool):
    """Modelspace mesh entities in file order, INSERTs expanded if asked."""
    for e in msp:
        kind = e.dxftype()
        if kind == "INSERT" and inserts:
            yield from _expand(e, depth=0)
        elif kind in ("3DFACE", "MESH", "POLYLINE"):
            yield e


class _InsertError(ValueError):
    """An INSERT ezdxf could not expand."""


def _expand(insert, depth: int):
    if depth > 16:  # blocks nested deeper than this are not followed
        return
    try:
        virtual = list(insert.virtual_entities())
    except Exception as exc:  # ezdxf refuses some transforms
        name = insert.dxf.get("name", "?")
        handle = insert.dxf.get("handle", "?")
        raise _InsertError(
            f"INSERT #{handle} of block {name!r} could not be expanded "
            f"({type(exc).__name__}: {exc}); read with inserts=False to skip "
            "INSERTs"
        ) from None
    for e in virtual:
        kind = e.dxftype()
        if kind == "INSERT":
            yield from _expand(e, depth + 1)
        elif kind in ("3DFACE", "MESH", "POLYLINE"):
            yield e


def _kind(e) -> str | None:
    kind = e.dxftype()
    if kind == "POLYLINE":
        if e.is_poly_face_mesh:
            return "POLYFACE"
        if e.is_polygon_mesh:
            return "POLYMESH"
        return None
    return kind


def _check_indices(path, what, face_idx, n_vertices):
    bad = [(k, i) for k, f in enumerate(face_idx) for i in f if not 0 <= i < n_vertices]
    if bad:
        k, i = bad[0]
        raise ValueError(
            f"{path}: {what}: face {k} indexes vertex {i} but the entity holds "
            f"{n_vertices} vertices (indices 0..{n_vertices - 1}); "
            f"{len(bad)} such index(es) in all"
        )


def read_dxf(path, *, layers=None, inserts=True, progress=None) -> DxfMesh:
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
        layers asked for), a non-finite coordinate, a face indexing a vertex
        its entity does not hold, or a MESH whose vertex count disagrees with
        its vertex list.  The message names the file and the entity.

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
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    content = path.read_bytes()
    binary = _sniff(path, content)
    doc = _parse(path, content, binary, progress)
    if layers is not None:
        if isinstance(layers, str):
            layers = [layers]
        wanted = {str(name).casefold() for name in layers}
    else:
        wanted = None

    msp = doc.modelspace()
    total = len(msp)
    pts: list[np.ndarray] = []
    corners: list[int] = []  # flat face indices
    sizes: list[int] = []
    face_layer: list[str] = []
    face_kind: list[str] = []
    face_handle: list[str] = []
    face_pts: list[tuple] = []  # pending 3DFACE corners, flushed in runs
    n_points = 0
    seen: Counter = Counter()
    claims = None

    def flush():
        nonlocal n_points
        if face_pts:
            arr = np.array(face_pts, dtype=FLOAT).reshape(-1, 3)
            pts.append(arr)
            face_pts.clear()
            n_points += arr.shape[0]

    entities = _entities(msp, inserts)
    done = -1
    while True:
        try:
            e = next(entities, None)
        except _InsertError as exc:
            raise ValueError(f"{path}: {exc}") from None
        if e is None:
            break
        done += 1
        if progress is not None and done % 20000 == 0:
            progress("entities", done, total)
        kind = _kind(e)
        if kind is None:
            continue
        seen[kind] += 1
        layer = e.dxf.get("layer", "0")
        if wanted is not None and layer.casefold() not in wanted:
            continue
        handle = e.dxf.get("handle", "") or ""
        if kind == "3DFACE":
            dxf = e.dxf
            c = [dxf.vtx0, dxf.vtx1, dxf.vtx2]
            if dxf.hasattr("vtx3") and dxf.vtx3 != c[2]:
                c.append(dxf.vtx3)
            k = len(c)
            base = n_points + len(face_pts) // 3
            for v in c:
                face_pts.extend((v[0], v[1], v[2]))
            corners.extend(range(base, base + k))
            sizes.append(k)
            face_layer.append(layer)
            face_kind.append(kind)
            face_handle.append(handle)
            continue
        flush()
        what = _describe(kind, handle, layer)
        if kind == "MESH":
            verts = np.array(e.vertices.values, dtype=FLOAT).reshape(-1, 3)
            if claims is None:
                claims = _mesh_vertex_claims(content) if not binary else {}
            claim = claims.get(handle.upper())
            if claim is not None and claim[0] != claim[1]:
                raise ValueError(
                    f"{path}: {what} claims {claim[0]} vertices but holds "
                    f"{claim[1]}: the entity is corrupt"
                )
            flist = [list(f) for f in e.faces]
        elif kind == "POLYFACE":
            vertices, proxies = e.indexed_faces()
            locations = [v.dxf.location for v in vertices]
            verts = np.array(locations, dtype=FLOAT).reshape(-1, 3)
            claim = int(e.dxf.get("m_count", 0) or 0)
            if claim > verts.shape[0]:
                raise ValueError(
                    f"{path}: {what} claims {claim} vertices but holds "
                    f"{verts.shape[0]}: the entity is corrupt"
                )
            flist = [list(p.indices) for p in proxies]
        else:  # POLYMESH
            m, n = int(e.dxf.m_count), int(e.dxf.n_count)
            verts = np.array([v.dxf.location for v in e.vertices], dtype=FLOAT).reshape(
                -1, 3
            )
            if verts.shape[0] != m * n:
                raise ValueError(
                    f"{path}: {what} claims {m} x {n} = {m * n} vertices but "
                    f"holds {verts.shape[0]}: the entity is corrupt"
                )
            rows = m if e.is_m_closed else m - 1
            cols = n if e.is_n_closed else n - 1
            i, j = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
            i, j = i.ravel(), j.ravel()
            i1, j1 = (i + 1) % m, (j + 1) % n
            quads = np.column_stack([i * n + j, i * n + j1, i1 * n + j1, i1 * n + j])
            flist = quads.tolist() if m > 1 and n > 1 else []
        _check_indices(path, what, flist, verts.shape[0])
        bad = ~np.isfinite(verts).all(axis=1)
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{path}: {what}: vertex {r} is {verts[r].tolist()}; coordinates "
                "must be finite"
            )
        for f in flist:
            corners.extend(x + n_points for x in f)
            sizes.append(len(f))
        face_layer.extend([layer] * len(flist))
        face_kind.extend([kind] * len(flist))
        face_handle.extend([handle] * len(flist))
        pts.append(verts)
        n_points += verts.shape[0]
    flush()

    if not sizes:
        found = ", ".join(f"{c} x {k}" for k, c in seen.items())
        others = Counter(e.dxftype() for e in msp)
        listed = ", ".join(f"{c} x {k}" for k, c in others.most_common(8))
        where = f" on layers {sorted(layers)}" if wanted is not None else ""
        raise ValueError(
            f"{path}: holds no mesh entity (3DFACE, MESH, POLYFACE or POLYMESH)"
            f"{where}; modelspace has {listed or 'no entities'}"
            + (f"; mesh entities elsewhere: {found}" if found else "")
        )

    points = np.concatenate(pts) if pts else np.zeros((0, 3), dtype=FLOAT)
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        r = int(np.flatnonzero(bad)[0])
        off = np.concatenate([[0], np.cumsum(sizes)])
        flat = np.asarray(corners, dtype=INDEX)
        f = int(np.searchsorted(off, np.flatnonzero(flat == r)[0], side="right") - 1)
        raise ValueError(
            f"{path}: {_describe(face_kind[f], face_handle[f], face_layer[f])}: "
            f"corner {points[r].tolist()} is not finite; coordinates must be finite"
        )
    faces = Faces(
        np.asarray(corners, dtype=INDEX),
        np.concatenate([[0], np.cumsum(np.asarray(sizes, dtype=INDEX))]),
    )
    triangles, triangle_face = fan(faces)
    if progress is not None:
        progress("entities", total, total)
    return DxfMesh(
        points=points,
        faces=faces,
        triangles=triangles,
        triangle_face=triangle_face,
        layers=np.asarray(face_layer, dtype=str),
        entity_types=np.asarray(face_kind, dtype=str),
        handles=np.asarray(face_handle, dtype=str),
        path=path,
    )


# --------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------


def _per_triangle(value, m: int, name: str) -> np.ndarray:
    if isinstance(value, str):
        return np.full(m, value, dtype=object)
    arr = np.asarray(value, dtype=object)
    if arr.shape != (m,):
        raise ValueError(
            f"{name} must be one string or one per triangle ({m},), got shape "
            f"{arr.shape}"
        )
    return arr


def _add_polyface(msp, verts: np.ndarray, tris: np.ndarray, layer: str):
    """A POLYFACE with exactly these vertices in this order."""
    from ezdxf.lldxf import const

    if verts.shape[0] > POLYFACE_MAX_VERTICES:
        raise ValueError(
            f"a POLYFACE holds at most {POLYFACE_MAX_VERTICES} vertices (its "
            f"face records are 16-bit) but layer {layer!r} needs "
            f"{verts.shape[0]}; write MESH or 3DFACE instead"
        )
    poly = msp.add_polyface(dxfattribs={"layer": layer})
    vflags = const.VTX_3D_POLYFACE_MESH_VERTEX | const.VTX_3D_POLYGON_MESH_VERTEX
    subs = []
    for p in verts.tolist():
        subs.append(
            poly._new_compound_entity(
                "VERTEX", {"layer": layer, "flags": vflags, "location": p}
            )
        )
    for a, b, c in (tris + 1).tolist():
        subs.append(
            poly._new_compound_entity(
                "VERTEX",
                {
                    "layer": layer,
                    "flags": const.VTX_3D_POLYFACE_MESH_VERTEX,
                    "location": (0.0, 0.0, 0.0),
                    "vtx0": a,
                    "vtx1": b,
                    "vtx2": c,
                },
            )
        )
    poly._sub_entities = subs
    poly.update_count(verts.shape[0], tris.shape[0])
    return poly


def write_dxf(
    path,
    points,
    triangles,
    *,
    entity="3dface",
    layers="0",
    source=None,
    dxfversion="R2013",
) -> Path:
    """Write triangles to a DXF file, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The destination, replaced only once the whole file is written.
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices.
    entity : str or (m,) sequence of str
        ``"3dface"``, ``"mesh"`` or ``"polyface"`` (case ignored), for all the
        triangles or one per triangle.
    layers : str or (m,) sequence of str
        The layer of all the triangles, or of each.
    source : str or os.PathLike, optional
        The file the mesh was read from: writing over it raises ValueError.
    dxfversion : str
        The DXF version written (MESH needs R2000 or later).

    Returns
    -------
    path : pathlib.Path

    Notes
    -----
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
    import ezdxf

    points, triangles = as_mesh(points, triangles)
    m = triangles.shape[0]
    if isinstance(entity, str):
        check_choice(entity.lower(), "entity", WRITE_ENTITIES)
    kinds = np.array(
        [str(k).lower() for k in _per_triangle(entity, m, "entity")], dtype=object
    )
    for k in set(kinds.tolist()):
        check_choice(k, "entity", WRITE_ENTITIES)
    lays = _per_triangle(layers, m, "layers")
    if any(not isinstance(name, str) or not name for name in set(lays.tolist())):
        raise ValueError("layers must be non-empty strings")
    if m == 0:
        raise ValueError("triangles is empty: a DXF file needs at least one face")

    doc = ezdxf.new(dxfversion)
    msp = doc.modelspace()
    keys = np.array([f"{a}\x00{b}" for a, b in zip(lays, kinds)], dtype=object)
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    single = len(first) == 1
    for g in order:
        sel = np.flatnonzero(inverse == g)
        layer, kind = str(lays[sel[0]]), str(kinds[sel[0]])
        if layer not in doc.layers:
            doc.layers.add(layer)
        tris = triangles[sel]
        if kind == "3dface":
            attribs = {"layer": layer}
            corners = points[tris].tolist()
            for a, b, c in corners:
                msp.add_3dface([a, b, c, c], dxfattribs=attribs)
            continue
        if single:
            verts, local = points, tris
        else:
            used, local = np.unique(tris, return_inverse=True)
            verts, local = points[used], local.reshape(-1, 3)
        if kind == "mesh":
            mesh = msp.add_mesh(dxfattribs={"layer": layer})
            with mesh.edit_data() as data:
                data.vertices = verts.tolist()
                data.faces = local.tolist()
        else:
            _add_polyface(msp, verts, local, layer)

    with atomic_output(path, source=source) as tmp:
        doc.saveas(os.fspath(tmp))
    return Path(path)
