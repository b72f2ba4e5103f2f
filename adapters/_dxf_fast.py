"""A vectorised reader of ASCII DXF mesh entities (3DFACE, MESH, POLYFACE,
POLYMESH).

The tag stream and its numbers come from :mod:`._dxf_tags` (NumPy over the
raw bytes, never a Python object per tag); :func:`read_tags` reads the
ENTITIES section's 3DFACE, MESH, POLYFACE and POLYMESH entities from it
(each kind parsed by :mod:`._dxf_kinds`) into what ``read_dxf``'s ezdxf path
gives for the same file; INSERTs are expanded from the BLOCKS section's
mesh entities, parsed the same way, by :mod:`._dxf_blocks`.

Whatever this reader does not handle makes it *decline* (return None) so the
caller falls back to ezdxf: binary DXF, a lone CR line ending, a group code
it cannot read, an odd structure (anything but sections, no single ENTITIES
section, a HEADER ezdxf would refuse, the rest of the file with its ENTITIES
emptied refused by ezdxf's loader, an INSERT :mod:`._dxf_blocks` does not
follow, paper space entities, a VERTEX outside a POLYLINE), an entity laid
out otherwise than it expects (a repeated or missing coordinate, a MESH
whose counts or face sizes disagree with its tags, a face index out of
range, a handle on some mesh entities only), a non-ASCII or escaped layer
name, a non-finite value.  It never guesses; the ezdxf path then reads the
file, or says what is wrong.

A value that does not parse as a number where the group code says there is
one (``6641874.7O655``, ``0x1p3``) is an error, not something to repair:
:func:`check_values` raises ValueError naming the file, the line and the
text, for the ezdxf path too (whose recovering loader would repair it).
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np
import numpy.typing as npt

from geoml_math._numeric import FLOAT, INDEX

from ._dxf_blocks import Decline, blocks_of, expand, insert_plan, rest_of_file
from ._dxf_entities import MAX_INSERT_DEPTH, MAX_INSERTED
from ._dxf_kinds import entity_ints, faces_3d, meshes, one_per_entity, polylines
from ._dxf_raw import parse_dxf
from ._dxf_tags import Tags, check_values, scan_tags

__all__ = ["read_fast", "read_tags", "file_handles"]

#: What a read gives: points (n, 3), indices (k,), offsets (f + 1,), then
#: per face its layer, entity type and handle.
_Read = tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.str_],
    npt.NDArray[np.str_],
    npt.NDArray[np.str_],
]


# --------------------------------------------------------------------------
# Structure
# --------------------------------------------------------------------------


_SECTIONS: tuple[bytes, ...] = (b"HEADER", b"CLASSES", b"TABLES", b"BLOCKS")
_SECTIONS += (b"ENTITIES", b"OBJECTS", b"THUMBNAILIMAGE", b"ACDSDATA")


def _section(tags: Tags, zeros: np.ndarray, names: np.ndarray, name: bytes):
    """The tag range ``[a, b)`` of the one section named ``name``, and
    whether the file has sections other than it and HEADER; or None.

    None too unless the file is sections and nothing else (``0 SECTION``,
    ``2`` a known name, ..., ``0 ENDSEC``; then ``0 EOF``), each name once,
    and a HEADER section, if any, is pairs of a ``9 $NAME`` and one value
    (ezdxf refuses the file otherwise).
    """
    code = tags.code
    is_sec = names == b"SECTION"
    is_end = names == b"ENDSEC"
    depth = np.cumsum(is_sec.astype(np.int8) - is_end)
    # SECTION opens (depth 1), ENDSEC closes (depth 0), EOF last at depth 0
    if depth.min(initial=0) < 0 or depth.max(initial=0) > 1 or depth[-1] != 0:
        return None
    top = ~is_sec & ~is_end & (depth == 0)
    if top.sum() != 1 or names[-1] != b"EOF" or not top[-1]:
        return None
    sec = zeros[is_sec]
    if (sec + 1 >= len(code)).any() or (code[sec + 1] != 2).any():
        return None
    keys = tags.keys(sec + 1, 15)
    keys[tags.width[sec + 1] > 14] = b"?"
    if not np.isin(keys, _SECTIONS).all() or len(np.unique(keys)) != len(keys):
        return None
    ends = zeros[is_end]
    head = np.flatnonzero(keys == b"HEADER")
    if head.size and not _header_ok(tags, int(sec[head[0]]) + 2, int(ends[head[0]])):
        return None
    hit = np.flatnonzero(keys == name)
    if hit.size != 1:
        return None
    others = bool(np.isin(keys, (b"HEADER", name), invert=True).any())
    return int(sec[hit[0]]) + 2, int(ends[hit[0]]), others


def _header_ok(tags: Tags, a: int, b: int) -> bool:
    """HEADER tags ``[a, b)``: ``9 $NAME`` then one value (a point's x, y and
    z tags count as one), as ezdxf's header validator asks."""
    c = tags.code[a:b]
    point = ((c >= 10) & (c < 19)) | ((c >= 110) & (c < 113)) | (c == 210)
    point |= (c >= 1010) & (c < 1014)
    y = np.zeros(len(c), dtype=bool)
    y[1:] = point[:-1] & (c[1:] == c[:-1] + 10)
    z = np.zeros(len(c), dtype=bool)
    z[2:] = y[1:-1] & (c[2:] == c[:-2] + 20)
    c = c[~(y | z)]
    if len(c) % 2 or (c[0::2] != 9).any() or (c[1::2] == 9).any():
        return False
    rows = np.flatnonzero(tags.code[a:b] == 9) + a
    return bool((tags.buf[tags.start[rows]] == ord("$")).all())


def read_fast(path: os.PathLike | str, content: bytes, **options) -> _Read | None:
    """The mesh entities of ASCII DXF ``content``, or None to fall back:
    :func:`read_tags` (which takes the same keyword ``options``) on the tags
    :func:`scan_tags` finds in it."""
    tags = scan_tags(content)
    return None if tags is None else read_tags(path, tags, **options)


def read_tags(
    path: os.PathLike | str,
    tags: Tags,
    *,
    wanted: set[str] | None = None,
    inserts: bool = True,
    progress: Callable[[str, int, int], object] | None = None,
    max_insert_depth: int = MAX_INSERT_DEPTH,
    max_inserted: int = MAX_INSERTED,
) -> _Read | None:
    """The mesh entities of the tags of an ASCII DXF file, or None to fall
    back.

    Parameters
    ----------
    path : pathlib.Path
        Named in errors.
    tags : Tags
        The file's tag stream, as :func:`scan_tags` found it.
    wanted : set of str, optional
        Casefolded layer names to keep (None: every layer).
    inserts : bool
        Whether INSERTs are expanded into the mesh entities of their blocks
        (:mod:`._dxf_blocks`), as the ezdxf path expands them.
    progress : callable, optional
        ``progress(stage, done, total)``, as ``read_dxf`` takes it.
    max_insert_depth, max_inserted : int
        ``read_dxf``'s limits on INSERTs: past them the reader declines and
        the ezdxf path refuses the file, with its own error.

    Returns
    -------
    None, or a tuple ``(points (n, 3), indices (k,), offsets (f + 1,),
    layers (f,), kinds (f,), handles (f,))``.

    Raises
    ------
    ValueError
        A floating-point value that is not a number (line and text named).
    """
    total = int(tags.start[-1]) if len(tags.start) else 0
    if progress is not None:
        progress("parsing", 0, total)
    fval, nonfinite = check_values(path, tags)  # each tag's float, or nan
    if nonfinite:
        return None
    box = [fval]  # handed over: _read_entities frees it before assembling
    del fval
    limits = (max_insert_depth, max_inserted)
    out = _read_entities(path, tags, box, wanted, inserts, limits)
    if progress is not None and out is not None:
        progress("parsing", total, total)
        progress("entities", len(out[3]), len(out[3]))
    return out


def file_handles(tags: Tags) -> set[str]:
    """Every handle the file writes (group code 5), upper case."""
    rows = np.flatnonzero(tags.code == 5)
    return {tags.text(int(i)).decode("latin-1").strip().upper() for i in rows}


class _Section:
    """One section's entities as the fast reader parsed them: per entity
    its tag range, type, layer and handle (bytes, and whether usable), and
    the 3DFACE corners and MESH / POLYFACE / POLYMESH parts."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


_HEX = np.zeros(256, dtype=bool)
_HEX[list(b"0123456789ABCDEFabcdef")] = True
_HEX[0] = True  # the padding of a shorter handle


def _kept_handles(keys: np.ndarray) -> np.ndarray:
    """Whether ezdxf keeps each handle as the file writes it: hex digits
    only, and not ``0`` (ezdxf makes up a new handle for one that is no hex
    number, ``420.0`` say, and refuses the file for ``0``)."""
    if keys.size == 0:
        return np.ones(0, dtype=bool)
    digits = keys.view(np.uint8).reshape(len(keys), keys.dtype.itemsize)
    return _HEX[digits].all(axis=1) & (keys != b"0")


def _parse_section(tags, zeros, names, a: int, b: int, fval):
    """The entities of the tag range ``[a, b)`` (``fval`` each tag's
    float), or None for what the reader does not take."""
    code = tags.code
    inside = (zeros >= a) & (zeros < b)
    ent, kind = zeros[inside], names[inside]
    if ent.size == 0 or ent[0] != a:
        return None
    sub = code[a:b]
    is_face, is_mesh = kind == b"3DFACE", kind == b"MESH"
    stop = np.append(ent[1:], b)
    eid = np.cumsum(sub == 0, dtype=np.int32) - 1  # entity of each tag
    fval = fval[a:b]
    polys = polylines(tags, sub, eid, a, fval, kind)
    if polys is None:
        return None
    parts = dict(polys)
    is_poly = np.zeros(len(ent), dtype=bool)
    is_poly[list(parts)] = True
    layer = one_per_entity(tags, sub, eid, a, 8, len(ent))
    handle = one_per_entity(tags, sub, eid, a, 5, len(ent))
    if layer is None or handle is None:
        return None
    handle = handle[0], handle[1] & _kept_handles(handle[0])
    pieces = faces_3d(sub, eid, fval, is_face)
    if pieces is None:
        return None
    mesh_parts = meshes(tags, sub, eid, a, fval, is_mesh, ent, stop)
    if mesh_parts is None:
        return None
    parts.update(mesh_parts)
    return _Section(
        a=a,
        b=b,
        sub=sub,
        eid=eid,
        ent=ent,
        kind=kind,
        stop=stop,
        is_face=is_face,
        face_no=np.cumsum(is_face) - 1,
        is_poly=is_poly,
        mine=is_face | is_mesh | is_poly,
        lay_keys=layer[0],
        lay_ok=layer[1],
        han_keys=handle[0],
        han_ok=handle[1],
        corners=pieces[0],
        n_corner=pieces[1],
        parts=parts,
    )


def _read_entities(path, tags, box, wanted, inserts, limits):
    code = tags.code
    zeros = np.flatnonzero(code == 0)
    names = tags.keys(zeros, 9)
    names[tags.width[zeros] > 8] = b"?"
    first = tags.buf[tags.start[zeros]]
    last = tags.buf[tags.start[zeros] + np.maximum(tags.width[zeros] - 1, 0)]
    if ((first == 32) | (last == 32)).any():  # ezdxf strips these: decline
        return None
    bounds = _section(tags, zeros, names, b"ENTITIES")
    if bounds is None:
        return None
    a, b, others = bounds
    inside = (zeros >= a) & (zeros < b)
    expand = inserts and (names[inside] == b"INSERT").any()
    if np.isin(code[a:b], (67, 410)).any():  # paper space, or a layout named
        return None
    fval = box.pop()
    sec = _parse_section(tags, zeros, names, a, b, fval)
    if sec is None:
        return None
    mine = np.flatnonzero(sec.mine)
    if mine.size == 0 and not expand:
        return None
    if not (sec.lay_ok[mine] & sec.han_ok[mine]).all():
        return None
    # ezdxf makes up a handle where the file has none; read_dxf blanks those
    # that are no handle of the file's, which is sure only with no handle
    if (sec.han_keys[mine] == b"").any() and (code == 5).any():
        return None
    keep = np.ones(len(sec.ent), dtype=bool)
    if wanted is not None:
        keep = _on_layers(sec.lay_keys, wanted)
    take = mine[keep[mine]]
    if expand:
        return _read_inserts(path, tags, zeros, names, fval, sec, take, wanted, limits)
    if take.size == 0:
        return None
    if others and not _rest_loads(path, tags, a, b):
        return None
    del fval, sec.eid  # the largest per-tag arrays, before the output is built
    return _assemble(take, sec, sec.parts, sec.lay_keys, sec.han_keys)


def _read_inserts(path, tags, zeros, names, fval, sec, take, wanted, limits):
    """The ENTITIES section ``sec`` with its INSERTs expanded from the
    BLOCKS section, as the ezdxf path expands them (:mod:`._dxf_blocks`)."""
    bounds = _section(tags, zeros, names, b"BLOCKS")
    if bounds is None:
        return None
    blk = _parse_section(tags, zeros, names, bounds[0], bounds[1], fval)
    if blk is None:
        return None
    n = len(blk.ent)
    name = one_per_entity(tags, blk.sub, blk.eid, blk.a, 2, n)
    flags = entity_ints(tags, blk.sub, blk.eid, blk.a, (70,), n, blk.kind == b"BLOCK")
    if name is None or flags is None:
        return None
    # a mesh kind must have parsed as a mesh (a 2D POLYLINE is none), on a
    # layer the reader takes
    okay = ~np.isin(blk.kind, _MESH_KINDS) | (blk.mine & blk.lay_ok & blk.han_ok)
    blocked = np.zeros(n, dtype=bool)
    blocked[blk.eid[np.isin(blk.sub, (67, 410))]] = True
    mesh_faces = np.zeros(n, dtype=np.int64)  # what max_inserted counts
    for e, part in blk.parts.items():
        mesh_faces[e] = len(part[1])
    blocks = blocks_of(
        blk.kind, name[0], name[1], flags[:, 0], okay, blocked, mesh_faces
    )
    if blocks is None:
        return None
    is_insert = sec.kind == b"INSERT"
    if (sec.kind == b"ATTRIB").any():
        return None
    # the rest of the file, for ezdxf: the ENTITIES' INSERTs, the BLOCKS
    # without their mesh entities, the other sections whole
    drop_e = np.flatnonzero(~is_insert)
    drop_b = np.flatnonzero(np.isin(blk.kind, _BLOCK_MESH))
    lo = np.concatenate([sec.ent[drop_e], blk.ent[drop_b]])
    hi = np.concatenate([sec.stop[drop_e], blk.stop[drop_b]])
    order = np.argsort(lo, kind="stable")
    rest = rest_of_file(tags, lo[order], hi[order])
    keep_b = np.ones(n, dtype=bool)
    if wanted is not None:
        keep_b = _on_layers(blk.lay_keys, wanted)
    try:
        plans = insert_plan(
            path, rest, blocks, int(is_insert.sum()), limits[0], limits[1]
        )
        pieces = expand(plans, blocks, blk, keep_b)
    except Decline:
        return None
    ins = np.flatnonzero(is_insert)
    take = np.union1d(take, ins)
    extra = {}
    m = len(sec.ent)
    for e, piece in zip(ins.tolist(), pieces):
        if piece is not None:
            v, s, flat, kinds, owner = piece
            extra[e] = (v, s, flat, kinds, owner + m)
    take = take[~is_insert[take] | np.isin(take, list(extra))]
    if take.size == 0:
        return None
    parts = {**sec.parts, **extra}
    lay_keys = np.concatenate([sec.lay_keys, blk.lay_keys])
    han_keys = np.concatenate([sec.han_keys, np.zeros(n, dtype=sec.han_keys.dtype)])
    return _assemble(take, sec, parts, lay_keys, han_keys)


#: The entity types that are mesh entities if they parse as one.
_MESH_KINDS = (b"3DFACE", b"MESH", b"POLYLINE")
#: The entity types cut out of the BLOCKS section for ezdxf's look at the rest.
_BLOCK_MESH = (b"3DFACE", b"MESH", b"POLYLINE", b"VERTEX", b"SEQEND")


def _rest_loads(path, tags: Tags, a: int, b: int) -> bool:
    """Whether ezdxf loads the file with its ENTITIES section emptied.

    What ezdxf refuses outside the entities (a table record without its
    subclass marker, a layout pointing at the wrong object, a broken
    BLOCKS structure) is ezdxf's own judgement, so ezdxf is asked, on the
    rest of the file only: a few thousand tags, some 10 ms for what ezdxf
    writes around the entities.  A refusal declines; ezdxf then reads the
    whole file and says what is wrong.
    """
    buf = tags.buf
    lo = int(tags.start[a - 1] + tags.width[a - 1])  # the end of "ENTITIES"
    lo += 2 if buf[lo] == 13 else 1
    hi = int(tags.start[b - 1] + tags.width[b - 1])  # the last value inside
    hi += 2 if buf[hi] == 13 else 1
    rest = buf[:lo].tobytes() + buf[hi:].tobytes()
    try:
        parse_dxf(path, rest, False, None)
    except ValueError:
        return False
    return True


def _on_layers(keys: np.ndarray, wanted) -> np.ndarray:
    uniq, inv = np.unique(keys, return_inverse=True)
    hit = np.array(  # latin-1: a name the reader does not take is no match
        [u.decode("latin-1").casefold() in wanted for u in uniq.tolist()], dtype=bool
    )
    return hit[inv.ravel()]


def _assemble(take, sec, parts, lay_keys, han_keys):
    """Points, faces and per-face tags of entities ``take``, in file order:
    runs of 3DFACEs at once, other entities one by one (an INSERT's part
    its expansion, its faces owned by BLOCKS entities numbered after the
    section's)."""
    is_face, corners, n_corner = sec.is_face, sec.corners, sec.n_corner
    face_no = sec.face_no
    sel_face = is_face[take]
    # runs: a new one at each non-3DFACE entity and after it
    new = np.ones(len(take), dtype=bool)
    new[1:] = ~(sel_face[1:] & sel_face[:-1])
    heads = np.flatnonzero(new).tolist() + [len(take)]
    pts, idx, sizes, per_face, kinds, base = [], [], [], [], [], 0
    for h, t in zip(heads[:-1], heads[1:]):
        e = take[h:t]
        if sel_face[h]:
            f = face_no[e]
            every = len(f) == len(corners) and f[0] == 0 and f[-1] == len(f) - 1
            if every and (n_corner == 3).all():  # all faces, all triangles
                p = corners[:, :3].reshape(-1, 3)
            else:
                keep = np.ones((len(f), 4), dtype=bool)
                keep[:, 3] = n_corner[f] == 4
                p = (corners if every else corners[f])[keep]
            pts.append(p)
            idx.append(np.arange(base, base + len(p), dtype=INDEX))
            sizes.append(n_corner[f])
            per_face.append(e)
            kinds.append(np.zeros(len(f), dtype=np.int8))
            base += len(p)
            continue
        part = parts[int(e[0])]
        v, s, flat = part[:3]
        pts.append(v)
        idx.append(flat + base)
        sizes.append(s)
        if len(part) == 5:  # an INSERT: each face its kind and owner
            kinds.append(part[3])
            per_face.append(part[4])
        else:
            per_face.append(np.full(len(s), e[0]))
            kinds.append(np.full(len(s), _KINDS.index(part[3]), dtype=np.int8))
        base += len(v)
    sizes = np.concatenate(sizes).astype(INDEX)
    if sizes.size == 0:
        return None
    points = np.concatenate(pts) if len(pts) > 1 else pts[0]
    indices = np.concatenate(idx) if len(idx) > 1 else idx[0]
    per_face = np.concatenate(per_face)
    kinds = np.concatenate(kinds)
    offsets = np.zeros(len(sizes) + 1, dtype=INDEX)
    np.cumsum(sizes, out=offsets[1:])
    present = [_KINDS[k] for k in np.flatnonzero(np.bincount(kinds, minlength=4))]
    names = np.array(_KINDS, dtype=f"U{max(map(len, present))}")
    return (
        np.ascontiguousarray(points, dtype=FLOAT),
        indices.astype(INDEX, copy=False),
        offsets,
        _strings(lay_keys[per_face]),
        names[kinds],
        _strings(han_keys[per_face]),
    )


_KINDS = ("3DFACE", "MESH", "POLYFACE", "POLYMESH")


def _strings(keys: np.ndarray) -> np.ndarray:
    """``S`` values (printable ASCII) as the ``str`` array
    ``np.asarray(list, dtype=str)`` gives: as wide as the longest.  Each
    byte widened to its UCS-4 code point in one cast, not a decode per
    value."""
    size = keys.dtype.itemsize
    if keys.size == 0 or size == 0:
        return keys.astype("U1")
    m = np.ascontiguousarray(keys).view(np.uint8).reshape(len(keys), size)
    used = np.flatnonzero((m != 0).any(axis=0))
    width = int(used[-1]) + 1 if used.size else 1
    wide = np.ascontiguousarray(m[:, :width], dtype=np.uint32)
    return wide.view(f"U{width}").reshape(len(keys))
