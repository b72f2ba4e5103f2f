"""A vectorised reader of ASCII DXF mesh entities (3DFACE, MESH, POLYFACE,
POLYMESH).

The tag stream and its numbers come from :mod:`._dxf_tags` (NumPy over the
raw bytes, never a Python object per tag); :func:`read_fast` reads the
ENTITIES section's 3DFACE, MESH, POLYFACE and POLYMESH entities from it into
what ``read_dxf``'s ezdxf path gives for the same file.

Whatever this reader does not handle makes it *decline* (return None) so the
caller falls back to ezdxf: binary DXF, a lone CR line ending, a group code it
cannot read, an odd structure (anything but sections, no single ENTITIES
section, a HEADER ezdxf would refuse, the rest of the file with its
ENTITIES emptied refused by ezdxf's loader, INSERTs to expand, paper space
entities, a VERTEX outside a POLYLINE), an entity laid out otherwise than it
expects (a repeated or missing coordinate, a MESH whose counts or face sizes
disagree with its tags, a face index out of range, a handle on some mesh
entities only), a non-ASCII or escaped layer name, a non-finite value.  It
never guesses; the ezdxf path then reads the file, or says what is wrong.

A value that does not parse as a number where the group code says there is
one (``6641874.7O655``, ``0x1p3``) is an error, not something to repair:
:func:`check_values` raises ValueError naming the file, the line and the
text, for the ezdxf path too (whose recovering loader would repair it).
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import FLOAT, INDEX

from ._dxf_entities import polymesh_quads
from ._dxf_raw import parse_dxf
from ._dxf_tags import WINDOW, Tags, check_values, parse_ints, scan_tags, where32

__all__ = ["read_fast", "read_tags", "file_handles"]


# --------------------------------------------------------------------------
# Structure
# --------------------------------------------------------------------------

_FACE_CODES = np.array([10, 20, 30, 11, 21, 31, 12, 22, 32, 13, 23, 33])


_SECTIONS = (b"HEADER", b"CLASSES", b"TABLES", b"BLOCKS", b"ENTITIES", b"OBJECTS")
_SECTIONS += (b"THUMBNAILIMAGE", b"ACDSDATA")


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


def read_fast(path, content: bytes, *, wanted=None, inserts=True, progress=None):
    """The mesh entities of ASCII DXF ``content``, or None to fall back.

    Parameters
    ----------
    path : pathlib.Path
        Named in errors.
    content : bytes
        The file.
    wanted : set of str, optional
        Casefolded layer names to keep (None: every layer).
    inserts : bool
        Whether INSERTs would be expanded (any INSERT then declines).
    progress : callable, optional
        ``progress(stage, done, total)``, as ``read_dxf`` takes it.

    Returns
    -------
    None, or a tuple ``(points (n, 3), indices (k,), offsets (f + 1,),
    layers (f,), kinds (f,), handles (f,))``.

    Raises
    ------
    ValueError
        A floating-point value that is not a number (line and text named).
    """
    tags = scan_tags(content)
    if tags is None:
        return None
    return read_tags(path, tags, wanted=wanted, inserts=inserts, progress=progress)


def read_tags(path, tags: Tags, *, wanted=None, inserts=True, progress=None):
    """:func:`read_fast` on the tags :func:`scan_tags` found."""
    total = int(tags.start[-1]) if len(tags.start) else 0
    if progress is not None:
        progress("parsing", 0, total)
    fval, nonfinite = check_values(path, tags)  # each tag's float, or nan
    if nonfinite:
        return None
    box = [fval]  # handed over: _read_entities frees it before assembling
    del fval
    out = _read_entities(path, tags, box, wanted, inserts)
    if progress is not None and out is not None:
        progress("parsing", total, total)
        progress("entities", len(out[3]), len(out[3]))
    return out


def file_handles(tags: Tags) -> set[str]:
    """Every handle the file writes (group code 5), upper case."""
    rows = np.flatnonzero(tags.code == 5)
    return {tags.text(int(i)).decode("latin-1").strip().upper() for i in rows}


def _read_entities(path, tags, box, wanted, inserts):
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
    ent, kind = zeros[inside], names[inside]
    if ent.size == 0 or ent[0] != a:
        return None
    if inserts and (kind == b"INSERT").any():
        return None
    sub = code[a:b]
    if np.isin(sub, (67, 410)).any():  # paper space, or a layout named
        return None
    is_face, is_mesh = kind == b"3DFACE", kind == b"MESH"
    stop = np.append(ent[1:], b)
    eid = np.cumsum(code[a:b] == 0, dtype=np.int32) - 1  # entity of each tag
    fval = box.pop()[a:b]
    polys = _polylines(tags, sub, eid, a, fval, kind)
    if polys is None:
        return None
    parts = dict(polys)
    is_poly = np.zeros(len(ent), dtype=bool)
    is_poly[list(parts)] = True
    mine = np.flatnonzero(is_face | is_mesh | is_poly)
    if mine.size == 0:
        return None

    layer = _one_per_entity(tags, sub, eid, a, 8, len(ent))
    handle = _one_per_entity(tags, sub, eid, a, 5, len(ent))
    if layer is None or handle is None:
        return None
    lay_keys, lay_ok = layer
    han_keys, han_ok = handle
    if not (lay_ok[mine] & han_ok[mine]).all():
        return None
    # ezdxf makes up a handle where the file has none; read_dxf blanks those
    # that are no handle of the file's, which is sure only with no handle
    if (han_keys[mine] == b"").any() and (code == 5).any():
        return None
    keep = np.ones(len(ent), dtype=bool)
    if wanted is not None:
        keep = _on_layers(lay_keys, wanted)
    pieces = _faces_3d(sub, eid, fval, is_face)
    if pieces is None:
        return None
    corners, n_corner = pieces
    meshes = _meshes(tags, sub, eid, a, fval, is_mesh, ent, stop)
    if meshes is None:
        return None
    parts.update(meshes)
    take = mine[keep[mine]]
    if take.size == 0:
        return None
    if others and not _rest_loads(path, tags, a, b):
        return None
    del fval, eid  # the largest per-tag arrays, before the output is built
    return _assemble(take, is_face, corners, n_corner, parts, lay_keys, han_keys)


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


def _one_per_entity(tags, sub, eid, a, c, n):
    """Per entity, the value of its one tag of code ``c`` as bytes (b"0"
    layer, b"" handle where there is none), and whether it is usable:
    at most one such tag, printable ASCII, no backslash."""
    at = np.flatnonzero(sub == c)
    count = np.bincount(eid[at], minlength=n)
    width = tags.width[at + a]
    if width.size and width.max() >= WINDOW:
        return None
    size = max(int(width.max()) if width.size else 1, 1)
    vals = np.full(n, b"0" if c == 8 else b"", dtype=f"S{size}")
    first = np.ones(len(at), dtype=bool)
    if at.size:
        first[1:] = eid[at][1:] != eid[at][:-1]
    m = tags.window[tags.start[at + a], :size]
    good = ((m >= 32) & (m < 127) & (m != 92)) | (np.arange(size) >= width[:, None])
    vals[eid[at][first]] = tags.keys(at[first] + a, size)
    ok = count <= 1
    ok[eid[at][~good.all(axis=1)]] = False
    if c == 8:
        ok[eid[at][width == 0]] = False
    return vals, ok


def _on_layers(keys: np.ndarray, wanted) -> np.ndarray:
    uniq, inv = np.unique(keys, return_inverse=True)
    hit = np.array(
        [u.decode("ascii").casefold() in wanted for u in uniq.tolist()], dtype=bool
    )
    return hit[inv.ravel()]


def _faces_3d(sub, eid, fval, is_face):
    """Every 3DFACE's four corners, (e, 4, 3), and 3 or 4 corners each."""
    nf = int(is_face.sum())
    if nf == 0:
        return np.zeros((0, 4, 3)), np.zeros(0, dtype=INDEX)
    coord = (sub >= 10) & (sub < 40)
    at = where32(coord & is_face[eid])
    if len(at) != 12 * nf:
        return None
    at = at.reshape(nf, 12)
    if not (sub[at] == _FACE_CODES).all():
        return None
    if (eid[at] != eid[at[:, :1]]).any():
        return None
    xyz = fval[at].reshape(nf, 4, 3)
    n = np.where((xyz[:, 3] == xyz[:, 2]).all(axis=1), 3, 4)
    return xyz, n


def _meshes(tags, sub, eid, a, fval, is_mesh, ent, stop):
    """Per MESH (in order): (vertices (n, 3), face sizes, flat indices)."""
    out = {}
    for e in np.flatnonzero(is_mesh).tolist():
        lo, hi = int(ent[e]) - a, int(stop[e]) - a
        part = _one_mesh(tags, sub[lo:hi], fval[lo:hi], lo + a)
        if part is None:
            return None
        out[e] = (*part, "MESH")
    return out


def _one_mesh(tags, c, fv, base):
    """One MESH from its tags: exactly one 92 count, that many vertices, one
    93 count and that many 90 tags that cut into faces exactly."""
    if (c == 310).any() or (c == 92).sum() != 1 or (c == 93).sum() != 1:
        return None
    subclass = np.flatnonzero(c == 100)
    i92, i93 = int(np.flatnonzero(c == 92)[0]), int(np.flatnonzero(c == 93)[0])
    if len(subclass) != 2 or subclass[1] > i92 or i93 < i92:
        return None
    counts = parse_ints(tags, np.array([i92, i93]) + base)
    if counts is None:
        return None
    nv, nf = int(counts[0]), int(counts[1])
    if nv < 1 or nf < 1:
        return None
    vt = c[i92 + 1 : i92 + 1 + 3 * nv]
    if len(vt) != 3 * nv or not (vt.reshape(nv, 3) == [10, 20, 30]).all():
        return None
    if i92 + 1 + 3 * nv < len(c) and c[i92 + 1 + 3 * nv] == 10:
        return None
    if i93 != i92 + 1 + 3 * nv and (c[i92 + 1 + 3 * nv : i93] == 10).any():
        return None
    verts = fv[i92 + 1 : i92 + 1 + 3 * nv].reshape(nv, 3)
    ft = c[i93 + 1 : i93 + 1 + nf]
    if len(ft) != nf or not (ft == 90).all():
        return None
    if i93 + 1 + nf < len(c) and c[i93 + 1 + nf] == 90:
        return None
    items = parse_ints(tags, np.arange(i93 + 1, i93 + 1 + nf) + base)
    if items is None:
        return None
    first = int(items[0])
    # a face of fewer than 3 corners is declined: the ezdxf path names it
    if first >= 3 and nf % (first + 1) == 0:  # faces all of one size
        rows = items.reshape(-1, first + 1)
        if (rows[:, 0] == first).all():
            flat = rows[:, 1:].ravel()
            if (flat < 0).any() or (flat >= nv).any():
                return None
            return verts, np.full(len(rows), first, dtype=INDEX), flat
    sizes, flat, k = [], [], 0
    items_l = items.tolist()
    while k < nf:  # the face-size chain, one face at a time
        s = items_l[k]
        if s < 3 or k + 1 + s > nf:
            return None
        sizes.append(s)
        flat.append(items[k + 1 : k + 1 + s])
        k += 1 + s
    flat = np.concatenate(flat)
    if (flat < 0).any() or (flat >= nv).any():
        return None
    return verts, np.asarray(sizes, dtype=INDEX), flat


def _entity_ints(tags, sub, eid, a, codes, n, default=0):
    """Per entity, the integer of its one tag of each of ``codes``
    (``default`` where there is none): (n, len(codes)) int64, or None where
    a tag repeats or does not hold a plain integer."""
    out = np.full((n, len(codes)), default, dtype=INDEX)
    for j, c in enumerate(codes):
        at = np.flatnonzero(sub == c)
        if np.bincount(eid[at], minlength=n).max(initial=0) > 1:
            return None
        vals = parse_ints(tags, at + a)
        if vals is None:
            return None
        out[eid[at], j] = vals
    return out


def _polylines(tags, sub, eid, a, fval, kind):
    """POLYFACE and POLYMESH entities: ``[(entity, part)]``, or None.

    A POLYLINE is followed by its VERTEX entities and a SEQEND, nothing
    else; a POLYFACE's vertices are flagged 64 + 128 and its face records
    128 (ezdxf counts anything else as a face record: declined); a
    POLYMESH's vertices are all its VERTEXes, ``M x N`` of them.
    """
    is_pl, is_vx, is_sq = kind == b"POLYLINE", kind == b"VERTEX", kind == b"SEQEND"
    if not (is_pl.any() or is_vx.any() or is_sq.any()):
        return []
    prev = np.concatenate([[b"?"], kind[:-1]])
    nxt = np.concatenate([kind[1:], [b"?"]])
    inner = is_pl | is_vx
    if not np.isin(prev[is_vx | is_sq], [b"POLYLINE", b"VERTEX"]).all():
        return None
    if not np.isin(nxt[inner], [b"VERTEX", b"SEQEND"]).all():
        return None
    n = len(kind)
    ints = _entity_ints(tags, sub, eid, a, (70, 71, 72, 73, 74), n)
    if ints is None:
        return None
    flags = ints[:, 0]
    vx = np.flatnonzero(is_vx)
    at = np.flatnonzero((sub == 10) & is_vx[eid])
    if len(at) != len(vx) or (eid[at] != vx).any():
        return None
    if at.size and not ((sub[at + 1] == 20) & (sub[at + 2] == 30)).all():
        return None
    if ((sub == 20) | (sub == 30))[is_vx[eid]].sum() != 2 * len(vx):
        return None
    loc = np.column_stack([fval[at], fval[at + 1], fval[at + 2]])
    out = []
    pls = np.flatnonzero(is_pl)
    owner = np.searchsorted(pls, vx) - 1  # the POLYLINE each VERTEX is in
    cut = np.searchsorted(owner, np.arange(len(pls) + 1))
    for i, e in enumerate(pls.tolist()):
        f = int(flags[e])
        rows = slice(cut[i], cut[i + 1])
        if f & 64:
            part = _polyface(loc[rows], flags[vx[rows]], ints[vx[rows], 1:], ints[e, 1])
        elif f & 16:
            part = _polymesh(loc[rows], ints[e, 1], ints[e, 2], f)
        else:
            continue
        if part is None:
            return None
        out.append((e, part))
    return out


def _polyface(loc, vflags, idx, claim):
    kind = vflags & 192
    if not np.isin(kind, (128, 192)).all():
        return None
    verts = loc[kind == 192]
    rec = idx[kind == 128]
    if claim > len(verts):
        return None
    used = rec != 0
    flat = np.abs(rec[used]) - 1
    if (flat >= len(verts)).any():
        return None
    return verts, used.sum(axis=1).astype(INDEX), flat.astype(INDEX), "POLYFACE"


def _polymesh(loc, m, n, flags):
    m, n = int(m), int(n)
    if len(loc) != m * n or m < 0 or n < 0:
        return None
    quads = polymesh_quads(m, n, bool(flags & 1), bool(flags & 32))
    sizes = np.full(len(quads), 4, dtype=INDEX)
    return loc, sizes, quads.ravel().astype(INDEX), "POLYMESH"


def _assemble(take, is_face, corners, n_corner, parts, lay_keys, han_keys):
    """Points, faces and per-face tags of entities ``take``, in file order:
    runs of 3DFACEs at once, other entities one by one."""
    face_no = np.cumsum(is_face) - 1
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
        v, s, flat, name = parts[int(e[0])]
        pts.append(v)
        idx.append(flat + base)
        sizes.append(s)
        per_face.append(np.full(len(s), e[0]))
        kinds.append(np.full(len(s), _KINDS.index(name), dtype=np.int8))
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
    """``S`` values as the ``str`` array ``np.asarray(list, dtype=str)``
    gives: as wide as the longest."""
    width = max(int(np.char.str_len(keys).max()) if keys.size else 1, 1)
    return keys.astype(f"S{width}").astype(f"U{width}")
