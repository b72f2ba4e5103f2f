"""INSERTs of mesh blocks for the fast DXF reader, expanded as ezdxf does.

The fast reader (:mod:`._dxf_fast`) parses the BLOCKS section's mesh
entities with the same vectorised machinery as the ENTITIES section's; what
an INSERT *means* (which block its name finds, the block's base point, its
matrix, a MINSERT's grid, a nested INSERT re-expressed in the outer one's
coordinates) is left to ezdxf, asked on the file with its mesh entities cut
out (:func:`rest_of_file`: the INSERTs, the block definitions and the tables,
a few thousand tags).  :func:`insert_plan` walks those INSERTs exactly as the
ezdxf path's expansion in :mod:`._dxf_entities` does (the same
:class:`InsertCounts` multiplied out up front, the same depth, cycle and
``max_inserted`` checks, the same ``multi_insert``, ``matrix44`` and nested
``copy().transform(m)`` calls), and :func:`expand` applies each matrix to the
block's points in NumPy with the operations of ezdxf's
``Matrix44.transform`` (``x*m0 + y*m4 + z*m8 + m12``, left to right, in
float64), so the points are the ezdxf path's to the last bit.

Whatever this does not model raises :class:`Decline` and the caller falls
back to ezdxf, which reads the file or says what is wrong: a limit the
ezdxf path would refuse (its error is then its own), a block that is
anonymous, an XREF, holds attribute definitions or anything but 3DFACE,
MESH, POLYFACE, POLYMESH and INSERT entities, paper-space or layout codes
in a block, an INSERT with ATTRIBs, a nested INSERT ezdxf cannot re-express
(non-uniform scale under rotation), a transformed point that is not finite,
ezdxf's pure-Python matrices (whose MESH transform is a BLAS product).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt

from geoml_math._numeric import FLOAT, INDEX

from ._dxf_entities import InsertCounts, InsertError, check_chain
from ._dxf_raw import parse_dxf
from ._dxf_tags import Tags

__all__ = ["Decline", "Block", "blocks_of", "rest_of_file", "insert_plan", "expand"]

#: The entity kinds a block may hold for the fast path, beside INSERT.
_MESH_KINDS = (b"3DFACE", b"MESH", b"POLYLINE", b"VERTEX", b"SEQEND")
#: Block-type flags (group code 70) the fast path reads: 64, referenced.
_PLAIN_FLAGS = 64
#: The per-face kind codes of the fast reader (its ``_KINDS`` order).
KIND_CODES = {"3DFACE": 0, "MESH": 1, "POLYFACE": 2, "POLYMESH": 3}


class Decline(Exception):
    """The fast path leaves the file to ezdxf."""


class _Run:
    """A run of a block's mesh entities as :class:`InsertCounts` counts
    them (:func:`._dxf_entities.faces_of`): one MESH of the run's faces."""

    __slots__ = ("faces",)

    def __init__(self, faces: int):
        self.faces = range(faces)  # len() is all faces_of asks of it

    def dxftype(self) -> str:
        return "MESH"


class Block:
    """One block definition of the BLOCKS section, as the fast reader
    parsed it: its name, flags, whether the fast path reads it, and its
    contents in file order (``order``: ``("seg", k)`` or ``("insert", k)``),
    its mesh entities cut into runs (``segments``, arrays of entity numbers
    in the section) between its INSERTs, and each run's faces as
    ``max_inserted`` counts them (``faces``)."""

    def __init__(self, name: str, flags: int, ok: bool, mesh, inserts, weight):
        self.name, self.flags, self.ok = name, flags, ok
        self.n_inserts = len(inserts)
        cut = np.searchsorted(mesh, inserts)
        self.segments = [part for part in np.split(mesh, cut)]
        self.faces = [int(weight[part].sum()) for part in self.segments]
        self.order: list = []
        for k, part in enumerate(self.segments):
            if part.size:
                self.order.append(("seg", k))
            if k < len(inserts):
                self.order.append(("insert", k))

    def merged(self, inserts: list) -> list:
        """The block's entities for :class:`InsertCounts`: ezdxf's INSERTs
        and a :class:`_Run` per run of mesh entities, in file order."""
        out, it = [], iter(inserts)
        for what, k in self.order:
            if what == "insert":
                out.append(next(it))
            else:
                out.append(_Run(self.faces[k]))
        return out


def blocks_of(
    kind: np.ndarray,
    names: np.ndarray,
    name_ok: np.ndarray,
    flags: np.ndarray,
    sec_ok: np.ndarray,
    blocked: np.ndarray,
    mesh_faces: np.ndarray,
) -> dict[str, Block] | None:
    """The block definitions of a BLOCKS section, by exact name, or None.

    ``kind`` holds each entity's type (``BLOCK`` ... ``ENDBLK``, the
    contents between), ``names`` / ``name_ok`` its code-2 value and whether
    it is one printable ASCII value, ``flags`` its code-70 integer,
    ``sec_ok`` whether each mesh entity parsed, ``blocked`` whether an
    entity carries paper-space or layout codes (67, 410), ``mesh_faces``
    each MESH entity's faces (read elsewhere).  None for an odd
    structure or two blocks whose names are the same but for case.  A block
    holding what the fast path does not read is kept, not ``ok``: reading
    it is declined only if something inserts it.
    """
    opens = np.flatnonzero(kind == b"BLOCK")
    ends = np.flatnonzero(kind == b"ENDBLK")
    # BLOCK, its contents, ENDBLK; the next BLOCK at once; nothing else
    if len(opens) != len(ends) or (ends <= opens).any():
        return None
    if len(opens) and (opens[0] != 0 or ends[-1] != len(kind) - 1):
        return None
    if (opens[1:] != ends[:-1] + 1).any():
        return None
    bad = ~np.isin(kind, _MESH_KINDS + (b"INSERT", b"BLOCK", b"ENDBLK"))
    bad |= blocked | ~sec_ok
    bad_before = np.concatenate([[0], np.cumsum(bad)])
    mesh = np.flatnonzero(np.isin(kind, (b"3DFACE", b"MESH", b"POLYLINE")))
    weight = _faces_counted(kind, mesh_faces)
    inserts = np.flatnonzero(kind == b"INSERT")
    out: dict[str, Block] = {}
    folded = set()
    for o, e in zip(opens.tolist(), ends.tolist()):
        raw = names[o]
        name = raw.decode("ascii") if name_ok[o] else None
        if name is None or name != name.strip() or not name:
            continue  # never matched: an INSERT of it declines
        if name.casefold() in folded:
            return None
        folded.add(name.casefold())
        ok = bad_before[e] == bad_before[o + 1]
        m = mesh[np.searchsorted(mesh, o) : np.searchsorted(mesh, e)]
        i = inserts[np.searchsorted(inserts, o) : np.searchsorted(inserts, e)]
        out[name] = Block(name, int(flags[o]), bool(ok), m, i, weight)
    return out


def _faces_counted(kind: np.ndarray, mesh_faces: np.ndarray) -> np.ndarray:
    """Per entity, its faces as :func:`._dxf_entities.faces_of` counts them
    on ezdxf's entities: a 3DFACE one, a MESH ``mesh_faces``, a POLYLINE the
    VERTEX entities after it (ezdxf's ``vertices``), others nothing."""
    weight = np.zeros(len(kind), dtype=np.int64)
    weight[kind == b"3DFACE"] = 1
    is_mesh = kind == b"MESH"
    weight[is_mesh] = mesh_faces[is_mesh]
    lines = np.flatnonzero(kind == b"POLYLINE")
    if lines.size:
        other = np.append(np.flatnonzero(kind != b"VERTEX"), len(kind))
        after = other[np.searchsorted(other, lines, side="right")]
        weight[lines] = after - lines - 1
    return weight


def rest_of_file(tags: Tags, drop_lo: np.ndarray, drop_hi: np.ndarray) -> bytes:
    """The file's bytes without the entities whose tags are
    ``[drop_lo[i], drop_hi[i])`` (each from its ``0`` code line to its last
    value line, line breaks included), ascending and disjoint."""
    buf = tags.buf
    if drop_lo.size == 0:
        return buf.tobytes()
    after = _line_after(tags, drop_hi - 1)
    before = _line_after(tags, drop_lo - 1)
    keep_lo = np.concatenate([[0], after])
    keep_hi = np.concatenate([before, [len(buf)]])
    some = keep_hi > keep_lo  # between two dropped entities in a row: nothing
    keep_lo, keep_hi = keep_lo[some].tolist(), keep_hi[some].tolist()
    view = memoryview(buf)
    return b"".join(view[lo:hi] for lo, hi in zip(keep_lo, keep_hi))


def _line_after(tags: Tags, rows: np.ndarray) -> np.ndarray:
    """The byte offset after tag ``rows``' value line and its line break."""
    end = tags.start[rows].astype(np.int64) + tags.width[rows]
    cr = tags.buf[np.minimum(end, len(tags.buf) - 1)] == 13
    return np.minimum(end + 1 + cr, len(tags.buf))


class _Table:
    """The blocks as both readers see them: ezdxf's layout (its INSERTs,
    base point, name lookup) beside the fast reader's :class:`Block`."""

    def __init__(self, doc, blocks: dict[str, Block]):
        self.doc, self.blocks = doc, blocks
        self.seen: dict[int, tuple[Block, list]] = {}

    def mine(self, layout) -> tuple[Block, list]:
        """The fast reader's block for ezdxf's ``layout`` and the layout's
        INSERTs; Decline unless the two agree and the block is plain."""
        key = id(layout)
        if key in self.seen:
            return self.seen[key]
        name = layout.block.dxf.name if layout.block is not None else None
        blk = self.blocks.get(name) if isinstance(name, str) else None
        if blk is None or not blk.ok or blk.flags & ~_PLAIN_FLAGS:
            raise Decline
        if blk.name.startswith("*") or "|" in blk.name:  # anonymous, XREF
            raise Decline
        inserts = list(layout)
        if len(inserts) != blk.n_inserts or any(
            e.dxftype() != "INSERT" or e.attribs for e in inserts
        ):
            raise Decline
        self.seen[key] = (blk, inserts)
        return blk, inserts

    def get(self, name: str):
        """A block's entities for :class:`InsertCounts`, as ``doc.blocks.get``."""
        layout = self.doc.blocks.get(name)
        if layout is None:
            return None
        blk, inserts = self.mine(layout)
        return blk.merged(inserts)


def insert_plan(
    path: os.PathLike | str,
    rest: bytes,
    blocks: dict[str, Block],
    n_top: int,
    depth: int,
    most: int,
) -> list[list]:
    """Per modelspace INSERT, in file order, its mesh entity runs and their
    matrices: ``[(block, segment, 16 floats), ...]``, as the ezdxf path
    expands it; Decline wherever that path would refuse or this one cannot
    follow it.  ``rest`` is the file with its mesh entities cut out
    (:func:`rest_of_file`), ``n_top`` the INSERTs in its ENTITIES."""
    from ezdxf.math import Matrix44

    if not Matrix44.__module__.startswith("ezdxf.acc"):
        raise Decline  # the pure-Python MESH transform is a BLAS product
    try:
        doc = parse_dxf(Path(path), rest, False, None)
    except ValueError:
        raise Decline from None
    top = list(doc.modelspace())
    if len(top) != n_top or any(e.dxftype() != "INSERT" or e.attribs for e in top):
        raise Decline
    table = _Table(doc, blocks)
    counts = InsertCounts(table, depth)
    budget = [most]
    plans = []
    try:
        for e in top:
            if counts.of_insert(e, ()) > budget[0]:
                raise Decline
            pairs: list = []
            _walk(e, (), depth, budget, table, pairs)
            plans.append(pairs)
    except InsertError:
        raise Decline from None
    return plans


def _walk(insert, chain: tuple, depth: int, budget: list, table: _Table, pairs):
    """``_dxf_entities._expand`` on the rest of the file: the copies of
    ``insert`` (a MINSERT's every row and column), their matrices, and the
    nested INSERTs each copy's block re-expresses in its coordinates."""
    chain = check_chain(insert, chain, depth)
    try:
        copies = list(insert.multi_insert()) if insert.mcount > 1 else [insert]
        work = []
        for c in copies:
            m = c.matrix44()
            layout = c.block()
            if layout is None:
                raise Decline  # the ezdxf path names the missing block
            blk, inserts = table.mine(layout)
            for sub in inserts:  # re-expressible, or ezdxf expands it in place
                sub.copy().transform(m)  # (an InsertTransformationError)
            # the block holds INSERTs only (none: nothing to re-express)
            nested = list(c.virtual_entities()) if inserts else []
            if len(nested) != len(inserts):
                raise Decline
            work.append((tuple(m), blk, nested))
    except (Decline, InsertError):
        raise
    except Exception:  # ezdxf refuses a transform: the ezdxf path says so
        raise Decline from None
    for m, blk, nested in work:
        for what, k in blk.order:
            if what == "insert":
                _walk(nested[k], chain, depth, budget, table, pairs)
                continue
            budget[0] -= blk.faces[k]
            if budget[0] < 0:
                raise Decline
            pairs.append((blk.name, k, m))


def transform_points(
    points: npt.ArrayLike, matrices: npt.ArrayLike
) -> npt.NDArray[np.float64]:
    """``points`` (n, 3) under each of ``matrices`` (k, 16), as ezdxf's
    ``Matrix44.transform`` computes each coordinate: ``x*m[0] + y*m[4] +
    z*m[8] + m[12]`` and so on, left to right, in float64.

    Returns
    -------
    (k, n, 3) ndarray of float64
    """
    p = np.asarray(points, dtype=FLOAT)
    m = np.asarray(matrices, dtype=FLOAT)
    x, y, z = (np.ascontiguousarray(p[None, :, c]) for c in range(3))
    out = np.empty((3, m.shape[0], p.shape[0]), dtype=FLOAT)
    tmp = np.empty(out.shape[1:], dtype=FLOAT)
    for c in range(3):
        acc = out[c]
        np.multiply(x, m[:, c, None], out=acc)
        acc += np.multiply(y, m[:, 4 + c, None], out=tmp)
        acc += np.multiply(z, m[:, 8 + c, None], out=tmp)
        acc += m[:, 12 + c, None]
    return np.moveaxis(out, 0, 2)


class _Segment:
    """A run of a block's mesh entities on the wanted layers, laid out once:
    their points (3DFACEs with four corners each), the faces as flat
    indices into them, which entries and faces are 3DFACE fourth corners,
    and each face's owner (entity number) and kind code."""

    def __init__(self, entities: list[int], data):
        pts, flat, sizes, owner, kinds, fourth = [], [], [], [], [], []
        ents = np.asarray(entities, dtype=INDEX)
        face = data.is_face[ents]
        new = np.ones(len(ents), dtype=bool)  # runs of 3DFACEs, other entities
        new[1:] = ~(face[1:] & face[:-1])
        heads = np.flatnonzero(new).tolist() + [len(ents)]
        base = 0
        for h, t in zip(heads[:-1], heads[1:]):
            if face[h]:  # a run of 3DFACEs at once, four corners each
                run = ents[h:t]
                n = len(run)
                pts.append(data.corners[data.face_no[run]].reshape(-1, 3))
                flat.append(np.arange(base, base + 4 * n, dtype=INDEX))
                sizes.append(np.full(n, 4, dtype=INDEX))
                fourth.append(np.arange(base + 3, base + 4 * n, 4, dtype=INDEX))
                kinds.append(np.zeros(n, dtype=np.int8))
                owner.append(run)
                base += 4 * n
                continue
            e = int(ents[h])
            v, sz, fl, name = data.parts[e]
            pts.append(v)
            flat.append(fl.astype(INDEX) + base)
            sizes.append(sz.astype(INDEX))
            kinds.append(np.full(len(sz), KIND_CODES[name], dtype=np.int8))
            owner.append(np.full(len(sz), e, dtype=INDEX))
            base += len(v)
        rows4 = np.concatenate(fourth) if fourth else np.zeros(0, dtype=INDEX)
        self.points = np.concatenate(pts) if pts else np.zeros((0, 3), dtype=FLOAT)
        self.flat = np.concatenate(flat) if flat else np.zeros(0, dtype=INDEX)
        self.sizes = np.concatenate(sizes) if sizes else np.zeros(0, dtype=INDEX)
        self.owner = np.concatenate(owner) if owner else np.zeros(0, dtype=INDEX)
        self.kinds = np.concatenate(kinds) if kinds else np.zeros(0, dtype=np.int8)
        faces3 = np.flatnonzero(self.kinds == 0)
        entries = np.cumsum(self.sizes)[faces3] - 1  # a 3DFACE's fourth corner
        # a fourth corner equal to the third in the file stays equal under
        # any matrix (the same operations on equal numbers; -0.0 == 0.0):
        # those 3DFACEs are triangles in every copy, the others are looked at
        same = (self.points[rows4] == self.points[rows4 - 1]).all(axis=1)
        rows = np.ones(len(self.points), dtype=bool)
        rows[rows4[same]] = False
        entry = np.ones(len(self.flat), dtype=bool)
        entry[entries[same]] = False
        self.sizes[faces3[same]] = 3
        local, at = np.cumsum(rows) - 1, np.cumsum(entry) - 1
        self.points = self.points[rows]
        self.flat = local[self.flat[entry]]
        self.fourth = local[rows4[~same]]  # the rows of fourth corners left
        self.fourth_face = faces3[~same]
        self.fourth_entry = at[entries[~same]]

    def under(self, mats: np.ndarray):
        """The segment under each of ``mats`` (k, 16): the kept points
        ``(sum, 3)``, flat indices local to each copy, face sizes, and per
        copy the counts of points, entries and faces."""
        k = len(mats)
        t = transform_points(self.points, mats)
        if not np.isfinite(t).all():
            raise Decline  # the ezdxf path names the corner
        if not self.fourth.size:  # no 3DFACE left whose corners may meet
            n = len(self.points)
            return (
                t.reshape(-1, 3),
                np.tile(self.flat, k),
                np.tile(self.sizes, k),
                np.full(k, n, dtype=INDEX),
                np.full(k, len(self.flat), dtype=INDEX),
            )
        # a 3DFACE whose fourth corner now equals its third is a triangle
        quad = ~(t[:, self.fourth] == t[:, self.fourth - 1]).all(axis=2)
        if not quad.any():  # every 3DFACE a triangle in every copy
            rows, flat, sizes = self._triangles()
            return (
                t[:, rows].reshape(-1, 3),
                np.tile(flat, k),
                np.tile(sizes, k),
                np.full(k, len(rows), dtype=INDEX),
                np.full(k, len(flat), dtype=INDEX),
            )
        keep = np.ones(t.shape[:2], dtype=bool)
        keep[:, self.fourth] = quad
        local = np.cumsum(keep, axis=1) - 1
        entry = np.ones((k, len(self.flat)), dtype=bool)
        entry[:, self.fourth_entry] = quad
        sizes = np.broadcast_to(self.sizes, (k, len(self.sizes))).copy()
        sizes[:, self.fourth_face] = 3 + quad
        flat = np.take_along_axis(local, np.broadcast_to(self.flat, entry.shape), 1)
        return (
            t[keep],
            flat[entry],
            sizes.ravel(),
            keep.sum(axis=1),
            entry.sum(axis=1),
        )

    def _triangles(self):
        """The rows kept, flat indices and sizes when every 3DFACE of the
        segment is a triangle: what :meth:`under` gives each copy then."""
        keep = np.ones(len(self.points), dtype=bool)
        keep[self.fourth] = False
        entry = np.ones(len(self.flat), dtype=bool)
        entry[self.fourth_entry] = False
        sizes = self.sizes.copy()
        sizes[self.fourth_face] = 3
        local = np.cumsum(keep) - 1
        return np.flatnonzero(keep), local[self.flat[entry]], sizes


def ranges(starts: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """The concatenated ``arange(starts[i], starts[i] + lengths[i])``."""
    starts = np.asarray(starts, dtype=INDEX)
    lengths = np.asarray(lengths, dtype=INDEX)
    nz = lengths > 0
    starts, lengths = starts[nz], lengths[nz]
    total = int(lengths.sum())
    if total == 0:
        return np.zeros(0, dtype=INDEX)
    step = np.ones(total, dtype=INDEX)
    step[0] = starts[0]
    cut = np.cumsum(lengths)[:-1]
    step[cut] = starts[1:] - (starts[:-1] + lengths[:-1]) + 1
    return np.cumsum(step)


def expand(
    plans: list[list], blocks: dict[str, Block], data, keep: np.ndarray
) -> list[tuple | None]:
    """Per modelspace INSERT, what its expansion contributes: ``(points
    (n, 3), sizes (f,), flat (k,), kind codes (f,), owners (f,))``, the
    owners entity numbers of the BLOCKS section, or None for nothing on
    the wanted layers.  ``data`` is the BLOCKS section as the fast reader
    parsed it, ``keep`` its entities on the wanted layers.

    Each run of a block's mesh entities is transformed under all its
    matrices at once (:meth:`_Segment.under`); the copies are then gathered
    in the order the ezdxf path meets them.
    """
    segs: dict[tuple, _Segment | None] = {}
    users: dict[tuple, list] = {}  # per segment: (plan, pair, matrix) using it
    for p, pairs in enumerate(plans):
        for q, (name, k, m) in enumerate(pairs):
            key = (name, k)
            if key not in segs:
                ents = blocks[name].segments[k]
                ents = ents[keep[ents]]
                segs[key] = _Segment(ents, data) if ents.size else None
            if segs[key] is not None:
                users.setdefault(key, []).append((p, q, m))
    out: list = [None] * len(plans)
    if not users:
        return out
    done = _Copies([(segs[key], use) for key, use in users.items()])
    order = np.lexsort((done.rank, done.plan))
    cuts = np.searchsorted(done.plan[order], np.arange(len(plans) + 1))
    for p in range(len(plans)):
        if cuts[p] < cuts[p + 1]:
            out[p] = done.gather(order[cuts[p] : cuts[p + 1]])
    return out


class _Copies:
    """Every (segment, matrix) copy's points, flat indices and faces, one
    segment after another, with where each copy's lie (points, entries,
    faces: ``start`` and ``count``, ``(c, 3)``) and which plan and pair in
    it each copy is."""

    def __init__(self, work: list):
        plan, rank, counts, tmpl = [], [], [], []
        pts, flats, sizes, owners, kinds = [], [], [], [], []
        fbase = 0
        for seg, use in work:
            mats = np.array([m for _, _, m in use], dtype=FLOAT)
            t, flat, size, c_pts, c_ent = seg.under(mats)
            plan += [p for p, _, _ in use]
            rank += [q for _, q, _ in use]
            c = np.empty((len(use), 3), dtype=INDEX)
            c[:, 0], c[:, 1], c[:, 2] = c_pts, c_ent, len(seg.sizes)
            counts.append(c)
            tmpl.append(np.full(len(use), fbase, dtype=INDEX))
            fbase += len(seg.sizes)
            pts.append(t)
            flats.append(flat)
            sizes.append(size)
            owners.append(seg.owner)
            kinds.append(seg.kinds)
        self.plan = np.asarray(plan, dtype=INDEX)
        self.rank = np.asarray(rank, dtype=INDEX)
        self.count = np.concatenate(counts)
        self.start = np.cumsum(self.count, axis=0) - self.count
        self.tmpl = np.concatenate(tmpl)  # each copy's faces in the templates
        self.pts, self.flat = _joined(pts), _joined(flats)
        self.sizes, self.owner = _joined(sizes), _joined(owners)
        self.kinds = _joined(kinds)

    def gather(self, sel: np.ndarray) -> tuple:
        """The copies ``sel``, in that order, as one piece."""
        c, s = self.count[sel], self.start[sel]
        point_base = np.cumsum(c[:, 0]) - c[:, 0]
        flat = _pick(self.flat, s[:, 1], c[:, 1]) + np.repeat(point_base, c[:, 1])
        faces = ranges(self.tmpl[sel], c[:, 2])
        return (
            _pick(self.pts, s[:, 0], c[:, 0]),
            _pick(self.sizes, s[:, 2], c[:, 2]),
            flat,
            self.kinds[faces],
            self.owner[faces],
        )


def _joined(parts: list) -> np.ndarray:
    return parts[0] if len(parts) == 1 else np.concatenate(parts)


def _pick(values: np.ndarray, starts: np.ndarray, lengths: np.ndarray):
    """``values[ranges(starts, lengths)]``: a slice where the ranges follow
    one another."""
    if (starts[1:] == starts[:-1] + lengths[:-1]).all():
        return values[starts[0] : starts[-1] + lengths[-1]]
    return values[ranges(starts, lengths)]
