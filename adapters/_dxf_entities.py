"""DXF mesh entities read one kind at a time, gathered in file order.

:func:`gather_meshes` walks modelspace (INSERTs expanded into the mesh
entities of their blocks when asked) and hands each mesh entity to the
reader of its kind: a 3DFACE gives its corners (:func:`face_corners`), a
MESH, POLYFACE or POLYMESH its vertex list and faces (:func:`mesh_part`,
:func:`polyface_part`, :func:`polymesh_part`), each checked as it is read.
A :class:`MeshAccumulator` gathers the points, the faces and each face's
layer, entity type and handle: the file's own vertices in the file's own
order, each 3DFACE contributing its corners, none merged.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from geoml_math._numeric import FLOAT, INDEX

from ._dxf_raw import check_indices, entity_label, mesh_vertex_claims

__all__ = [
    "MeshAccumulator",
    "gather_meshes",
    "face_corners",
    "mesh_part",
    "polyface_part",
    "polymesh_part",
    "polymesh_quads",
    "MAX_INSERT_DEPTH",
    "MAX_INSERTED",
    "MESH_TYPES",
    "InsertError",
    "InsertCounts",
    "check_chain",
    "copies_of",
    "faces_of",
    "too_many",
]

#: The entity types that may hold a mesh (POLYFACE and POLYMESH are POLYLINEs).
MESH_TYPES = ("3DFACE", "MESH", "POLYLINE")


#: The deepest chain of INSERTs followed, and the most faces INSERTs may
#: bring in (counted by :func:`faces_of`), unless read_dxf is asked for more.
MAX_INSERT_DEPTH = 32
MAX_INSERTED = 1_000_000


def _entities(msp, inserts: bool, depth: int, most: int):
    """Modelspace mesh entities in file order, INSERTs expanded if asked.

    Each INSERT's expanded face count is multiplied out (:class:`InsertCounts`) before
    it is expanded, so a fan-out or a MINSERT past ``most`` is refused up
    front, not after expanding most of it.
    """
    budget = [most, most]
    counts = InsertCounts(None if msp.doc is None else msp.doc.blocks, depth)
    for e in msp:
        kind = e.dxftype()
        if kind == "INSERT" and inserts:
            need = counts.of_insert(e, ())
            if need > budget[0]:
                raise too_many(budget[1], e)
            yield from _expand(e, (), depth, budget)
        elif kind in MESH_TYPES:
            yield e


class InsertError(ValueError):
    """An INSERT ezdxf could not expand, or one past the limits."""


def too_many(most: int, insert) -> InsertError:
    name = insert.dxf.get("name", "?")
    handle = insert.dxf.get("handle", "?")
    return InsertError(
        f"INSERTs bring in more than {most} faces (the "
        f"limit; INSERT #{handle} of block {name!r} was being "
        "expanded); read with max_inserted raised, or inserts=False"
    )


def check_chain(insert, chain: tuple, depth: int) -> tuple:
    """``chain`` with the INSERT's block added; InsertError for a block
    inserting itself or a chain past ``depth``."""
    name = insert.dxf.get("name", "?")
    handle = insert.dxf.get("handle", "?")
    if name in chain:
        path = " -> ".join(map(repr, (*chain, name)))
        raise InsertError(
            f"INSERT #{handle} of block {name!r} inserts the block into itself "
            f"({path}); read with inserts=False to skip INSERTs"
        )
    chain = (*chain, name)
    if len(chain) > depth:
        raise InsertError(
            f"INSERTs nest {len(chain)} deep (blocks {' -> '.join(map(repr, chain))}"
            f"), past the limit of {depth}; read with max_insert_depth raised, "
            "or inserts=False"
        )
    return chain


def faces_of(e) -> int:
    """The faces a mesh entity counts for ``max_inserted``: a 3DFACE one, a
    MESH its faces, a POLYLINE (POLYFACE or POLYMESH) its VERTEX records,
    which bound its faces (a POLYFACE's records are its vertices and its
    faces; a POLYMESH of m x n vertices has at most m x n faces)."""
    kind = e.dxftype()
    if kind == "MESH":
        return len(e.faces)
    if kind == "POLYLINE":
        return len(e.vertices)
    return 1


def copies_of(insert) -> int:
    """How many copies an INSERT makes: rows x columns for a MINSERT."""
    try:
        return max(int(insert.mcount), 1)
    except (TypeError, ValueError, AttributeError):
        return 1


class InsertCounts:
    """The faces an INSERT brings in (:func:`faces_of`), multiplied out from
    the block definitions without expanding anything: a block's own mesh
    entities' faces plus, per INSERT in it, its copies times the inserted
    block's count.  Memoised
    per block, with each block's nesting height so the depth check holds
    wherever the block is met."""

    def __init__(self, blocks, depth: int):
        self.blocks = blocks  # .get(name): the block's entities, or None
        self.depth = depth
        self.memo: dict[str, tuple[int, int]] = {}

    def of_insert(self, insert, chain: tuple) -> int:
        """The faces ``insert`` (inside the blocks ``chain``) brings in."""
        return copies_of(insert) * self._block(insert, chain)[0]

    def _block(self, insert, chain: tuple) -> tuple[int, int]:
        """(faces, nesting height) of the block ``insert`` inserts."""
        name = insert.dxf.get("name", "?")
        known = self.memo.get(name)
        if known is not None:
            if len(chain) + known[1] > self.depth:  # raises the depth error
                self._walk(insert, chain)
            return known
        return self._walk(insert, chain)

    def _walk(self, insert, chain: tuple) -> tuple[int, int]:
        name = insert.dxf.get("name", "?")
        chain = check_chain(insert, chain, self.depth)
        block = None if self.blocks is None else self.blocks.get(name)
        total, height = 0, 1
        for e in block if block is not None else ():
            kind = e.dxftype()
            if kind == "INSERT":
                count, h = self._block(e, chain)
                total += copies_of(e) * count
                height = max(height, h + 1)
            elif kind in MESH_TYPES:
                total += faces_of(e)
        self.memo[name] = (total, height)
        return total, height


def _expand(insert, chain: tuple, depth: int, budget: list):
    """The mesh entities an INSERT (or MINSERT: every row and column)
    brings in, nested INSERTs followed; ``chain`` the blocks it is inside."""
    name = insert.dxf.get("name", "?")
    handle = insert.dxf.get("handle", "?")
    chain = check_chain(insert, chain, depth)
    try:
        copies = list(insert.multi_insert()) if insert.mcount > 1 else [insert]
        virtual = [e for c in copies for e in c.virtual_entities()]
    except Exception as exc:  # ezdxf refuses some transforms
        raise InsertError(
            f"INSERT #{handle} of block {name!r} could not be expanded "
            f"({type(exc).__name__}: {exc}); read with inserts=False to skip "
            "INSERTs"
        ) from None
    for e in virtual:
        kind = e.dxftype()
        if kind == "INSERT":
            yield from _expand(e, chain, depth, budget)
        elif kind in MESH_TYPES:
            budget[0] -= faces_of(e)
            if budget[0] < 0:
                raise too_many(budget[1], insert)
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


# --------------------------------------------------------------------------
# One reader per entity kind
# --------------------------------------------------------------------------


def face_corners(e) -> list:
    """A 3DFACE's corners: three, or four unless the fourth equals the third."""
    dxf = e.dxf
    c = [dxf.vtx0, dxf.vtx1, dxf.vtx2]
    if dxf.hasattr("vtx3") and dxf.vtx3 != c[2]:
        c.append(dxf.vtx3)
    return c


def mesh_part(path, e, what: str, claims, handle: str) -> tuple[np.ndarray, list]:
    """A MESH's vertices and faces, its vertex count checked against the one
    its group codes claim (``claims.get(handle)``: claimed and listed)."""
    verts = np.array(e.vertices.values, dtype=FLOAT).reshape(-1, 3)
    claim = claims.get(handle)
    if claim is not None and claim[0] is not None and claim[0] != claim[1]:
        raise ValueError(
            f"{path}: {what} claims {claim[0]} vertices but holds "
            f"{claim[1]}: the entity is corrupt"
        )
    if claim is not None and claim[2] is not None:
        raise ValueError(f"{path}: {what}: {claim[2]}: the entity is corrupt")
    faces = [list(f) for f in e.faces]
    for k, f in enumerate(faces):  # binary DXF, where there is no raw scan
        if len(f) < 3:
            raise ValueError(
                f"{path}: {what}: face {k} has {len(f)} corners, where a face "
                "has 3 or more: the entity is corrupt"
            )
    return verts, faces


def polyface_part(path, e, what: str) -> tuple[np.ndarray, list]:
    """A POLYFACE's vertices and faces."""
    vertices, proxies = e.indexed_faces()
    verts = _vertex_locations(path, what, vertices)
    claim = int(e.dxf.get("m_count", 0) or 0)
    if claim > verts.shape[0]:
        raise ValueError(
            f"{path}: {what} claims {claim} vertices but holds "
            f"{verts.shape[0]}: the entity is corrupt"
        )
    return verts, [list(p.indices) for p in proxies]


def _vertex_locations(path, what: str, vertices) -> np.ndarray:
    """(n, 3) float64: the locations of a POLYLINE's VERTEX entities; a
    location that is not three numbers (a broken file ezdxf's recovering
    loader let through) is a ValueError naming the file, the entity and the
    vertex."""
    rows = []
    for k, v in enumerate(vertices):
        loc = v.dxf.get("location")
        try:
            row = [float(x) for x in loc]
        except (TypeError, ValueError):
            row = None
        if row is None or len(row) != 3:
            raise ValueError(
                f"{path}: {what}: vertex {k} (VERTEX #{v.dxf.get('handle', '?')}) "
                f"has {'no location' if loc is None else f'location {loc!r}'}, "
                "where a vertex has 3 coordinates (group codes 10, 20, 30): the "
                "entity is corrupt"
            )
        rows.append(row)
    return np.array(rows, dtype=FLOAT).reshape(-1, 3)


def polymesh_part(path, e, what: str) -> tuple[np.ndarray, list]:
    """A POLYMESH's ``M x N`` vertices and its quads, wrapping where closed."""
    m, n = int(e.dxf.m_count), int(e.dxf.n_count)
    verts = _vertex_locations(path, what, e.vertices)
    if verts.shape[0] != m * n:
        raise ValueError(
            f"{path}: {what} claims {m} x {n} = {m * n} vertices but "
            f"holds {verts.shape[0]}: the entity is corrupt"
        )
    return verts, polymesh_quads(m, n, e.is_m_closed, e.is_n_closed).tolist()


def polymesh_quads(m: int, n: int, m_closed: bool, n_closed: bool) -> np.ndarray:
    """(q, 4) int64: the quads ``(i, j), (i, j+1), (i+1, j+1), (i+1, j)`` of
    an ``M x N`` POLYMESH, wrapping where closed; none unless M, N > 1."""
    if m <= 1 or n <= 1:
        return np.zeros((0, 4), dtype=INDEX)
    rows = m if m_closed else m - 1
    cols = n if n_closed else n - 1
    gi, gj = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    i, j = gi.ravel(), gj.ravel()
    i1, j1 = (i + 1) % m, (j + 1) % n
    return np.column_stack([i * n + j, i * n + j1, i1 * n + j1, i1 * n + j])


# --------------------------------------------------------------------------
# The accumulator
# --------------------------------------------------------------------------


class MeshAccumulator:
    """Points, faces and each face's layer, entity type and handle, in order.

    3DFACE corners are held as plain numbers and become one array per run of
    3DFACEs (:meth:`flush`), before the next entity's vertices, so the points
    stay in file order.
    """

    def __init__(self, path):
        self.path = path
        self.arrays: list[np.ndarray] = []  # the points, an array per run
        self.n_points = 0
        self.corners: list[int] = []  # flat face indices
        self.sizes: list[int] = []
        self.layers: list[str] = []
        self.kinds: list[str] = []
        self.handles: list[str] = []
        self.pending: list = []  # 3DFACE corners not yet in an array

    def _tag(self, count: int, layer: str, kind: str, handle: str) -> None:
        self.layers.extend([layer] * count)
        self.kinds.extend([kind] * count)
        self.handles.extend([handle] * count)

    def add_face(self, corners: list, layer: str, handle: str) -> None:
        """One 3DFACE: its corners become points of their own."""
        k = len(corners)
        base = self.n_points + len(self.pending) // 3
        for v in corners:
            self.pending.extend((v[0], v[1], v[2]))
        self.corners.extend(range(base, base + k))
        self.sizes.append(k)
        self._tag(1, layer, "3DFACE", handle)

    def flush(self) -> None:
        if self.pending:
            arr = np.array(self.pending, dtype=FLOAT).reshape(-1, 3)
            self.arrays.append(arr)
            self.pending.clear()
            self.n_points += arr.shape[0]

    def add_entity(self, kind, verts, faces, layer, handle, what) -> None:
        """A MESH, POLYFACE or POLYMESH: its vertex list and its faces."""
        path = self.path
        check_indices(path, what, faces, verts.shape[0])
        bad = ~np.isfinite(verts).all(axis=1)
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{path}: {what}: vertex {r} is {verts[r].tolist()}; coordinates "
                "must be finite"
            )
        for f in faces:
            self.corners.extend(x + self.n_points for x in f)
            self.sizes.append(len(f))
        self._tag(len(faces), layer, kind, handle)
        self.arrays.append(verts)
        self.n_points += verts.shape[0]

    def finish(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``points`` (n, 3), the flat face ``indices`` and their ``offsets``.

        A non-finite 3DFACE corner raises ValueError naming its entity.
        """
        self.flush()
        pts, sizes = self.arrays, self.sizes
        points = np.concatenate(pts) if pts else np.zeros((0, 3), dtype=FLOAT)
        bad = ~np.isfinite(points).all(axis=1)
        if bad.any():
            r = int(np.flatnonzero(bad)[0])
            off = np.concatenate([[0], np.cumsum(sizes)])
            flat = np.asarray(self.corners, dtype=INDEX)
            f = int(
                np.searchsorted(off, np.flatnonzero(flat == r)[0], side="right") - 1
            )
            what = entity_label(self.kinds[f], self.handles[f], self.layers[f])
            raise ValueError(
                f"{self.path}: {what}: corner {points[r].tolist()} is not finite; "
                "coordinates must be finite"
            )
        indices = np.asarray(self.corners, dtype=INDEX)
        offsets = np.concatenate([[0], np.cumsum(np.asarray(sizes, dtype=INDEX))])
        return points, indices, offsets


class _VertexClaims:
    """Per MESH handle, its claimed and listed vertex counts, scanned once."""

    def __init__(self, content: bytes, binary: bool):
        self.content, self.binary = content, binary
        self.claims: dict[str, tuple] | None = None

    def get(self, handle: str):
        if self.claims is None:
            self.claims = mesh_vertex_claims(self.content) if not self.binary else {}
        return self.claims.get(handle.upper()) if self.claims is not None else None


def gather_meshes(
    path,
    msp,
    *,
    content,
    binary,
    wanted,
    inserts,
    progress,
    max_insert_depth=MAX_INSERT_DEPTH,
    max_inserted=MAX_INSERTED,
) -> tuple[MeshAccumulator, Counter]:
    """Every mesh entity of ``msp`` on the ``wanted`` layers (None: all).

    Returns the accumulator and how many mesh entities of each kind there
    are on any layer.  ``progress("entities", done, total)`` is called every
    20000 entities.
    """
    found, seen = MeshAccumulator(path), Counter[str]()
    claims = _VertexClaims(content, binary)
    total = len(msp)
    entities = _entities(msp, inserts, max_insert_depth, max_inserted)
    done = -1
    while True:
        try:
            e = next(entities, None)
        except InsertError as exc:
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
            found.add_face(face_corners(e), layer, handle)
            continue
        found.flush()
        what = entity_label(kind, handle, layer)
        if kind == "MESH":
            verts, faces = mesh_part(path, e, what, claims, handle)
        elif kind == "POLYFACE":
            verts, faces = polyface_part(path, e, what)
        else:
            verts, faces = polymesh_part(path, e, what)
        found.add_entity(kind, verts, faces, layer, handle, what)
    return found, seen
