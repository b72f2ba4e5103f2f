"""The mesh entities of a DXF section's tag stream, one kind at a time.

Vectorised over the tags of a section (``sub`` their group codes, ``eid``
the entity of each, ``a`` the first tag's number, ``fval`` each tag's float):
:func:`faces_3d` every 3DFACE's corners, :func:`meshes` every MESH's
vertices and faces, :func:`polylines` every POLYFACE and POLYMESH, and
:func:`one_per_entity` / :func:`entity_ints` one tag's value per entity.
Each returns None for what it does not take (a repeated or missing
coordinate, counts that disagree with the tags, an index out of range), and
the fast reader (:mod:`._dxf_fast`) declines.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import INDEX

from ._dxf_entities import polymesh_quads
from ._dxf_tags import WINDOW, parse_ints, where32

__all__ = ["one_per_entity", "faces_3d", "meshes", "entity_ints", "polylines"]

_FACE_CODES = np.array([10, 20, 30, 11, 21, 31, 12, 22, 32, 13, 23, 33])


def one_per_entity(tags, sub, eid, a, c, n):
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


def faces_3d(sub, eid, fval, is_face):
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


def meshes(tags, sub, eid, a, fval, is_mesh, ent, stop):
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


def entity_ints(tags, sub, eid, a, codes, n, only, default=0):
    """Per entity, the integer of its one tag of each of ``codes``
    (``default`` where there is none): (n, len(codes)) int64, or None where
    a tag repeats or does not hold a plain integer; only the entities
    ``only`` (a mask) are read, the others left at ``default``."""
    out = np.full((n, len(codes)), default, dtype=INDEX)
    for j, c in enumerate(codes):
        at = np.flatnonzero((sub == c) & only[eid])
        if np.bincount(eid[at], minlength=n).max(initial=0) > 1:
            return None
        vals = parse_ints(tags, at + a)
        if vals is None:
            return None
        out[eid[at], j] = vals
    return out


def polylines(tags, sub, eid, a, fval, kind):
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
    ints = entity_ints(tags, sub, eid, a, (70, 71, 72, 73, 74), n, inner)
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
