"""Hostile files with a known answer (see :mod:`tests.fuzz.files`).

Each generator returns a :class:`~tests.fuzz.core.Case` whose payload holds
the format and ``expect``: a number of triangles, ``"error"``, a pair
``("count_or_error", n)`` where the limits may go either way, or None.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from tests.fuzz.core import Case
from tests.fuzz.files import BAD_NUMBERS, CONTROL, bases

MAX_DEPTH, MAX_INSERTED = 32, 1_000_000


def _doc():
    import ezdxf

    return ezdxf.new("R2010")


def _tri_block(doc, name, inserts=()):
    block = doc.blocks.new(name)
    block.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    for other in inserts:
        block.add_blockref(other, (1, 1))
    return block


def _case(name, index, path: Path, describe, fmt, expect):
    return Case(
        name, index, describe, payload={"format": fmt, "expect": expect}, files=[path]
    )


def self_insert(rng, index, workdir):
    k = rng.randint(1, 4)
    doc = _doc()
    names = [f"C{i}" for i in range(k)]
    for name in names:
        _tri_block(doc, name)
    for i, name in enumerate(names):
        doc.blocks.get(name).add_blockref(names[(i + 1) % k], (0, 0))
    doc.modelspace().add_blockref("C0", (0, 0))
    path = workdir / "self.dxf"
    doc.saveas(path)
    return _case(
        "read.dxf.self_insert", index, path, f"a cycle of {k} blocks", "dxf", "error"
    )


def deep_chain(rng, index, workdir):
    d = rng.choice([1, 5, 16, 17, 20, 21, 31, 32, 33, 34, 40, 64])
    doc = _doc()
    names = [f"B{i}" for i in range(d)]
    for i in reversed(range(d)):
        _tri_block(doc, names[i], names[i + 1 : i + 2])
    doc.modelspace().add_blockref("B0", (0, 0))
    doc.modelspace().add_3dface([(5, 5, 5), (6, 5, 5), (5, 6, 5)])
    path = workdir / "deep.dxf"
    doc.saveas(path)
    if d < MAX_DEPTH:
        expect = d + 1
    elif d <= MAX_DEPTH + 1:
        expect = ("count_or_error", d + 1)
    else:
        expect = "error"
    return _case("read.dxf.deep_chain", index, path, f"a chain {d} deep", "dxf", expect)


def fan_out(rng, index, workdir):
    f, levels = rng.choice([(10, 3), (3, 6), (20, 3), (100, 4), (1000, 3), (10, 7)])
    doc = _doc()
    _tri_block(doc, f"L{levels}")
    for level in reversed(range(levels)):
        _tri_block(doc, f"L{level}", [f"L{level + 1}"] * f)
    doc.modelspace().add_blockref("L0", (0, 0))
    path = workdir / "fan.dxf"
    doc.saveas(path)
    total = sum(f**k for k in range(levels + 1))
    expect = total if total <= MAX_INSERTED else "error"
    return _case(
        "read.dxf.fan_out",
        index,
        path,
        f"{f}**{levels} fan ({total} faces)",
        "dxf",
        expect,
    )


def minsert(rng, index, workdir):
    rows, cols = rng.choice(
        [(1, 1), (3, 3), (2, 7), (20, 20), (10000, 10000), (1, 2000000)]
    )
    doc = _doc()
    _tri_block(doc, "T")
    doc.modelspace().add_blockref("T", (0, 0)).grid(size=(rows, cols), spacing=(10, 10))
    path = workdir / "minsert.dxf"
    doc.saveas(path)
    expect = rows * cols if rows * cols <= MAX_INSERTED else "error"
    return _case(
        "read.dxf.minsert", index, path, f"MINSERT {rows} x {cols}", "dxf", expect
    )


def mesh_block_minsert(rng, index, workdir):
    """A block of one MESH of ``k`` faces, MINSERTed ``rows`` x ``cols``:
    the limit counts faces (k per copy), not entities (one per copy)."""
    k = rng.choice([1, 10, 1000])
    rows, cols = rng.choice([(1, 1), (3, 3), (10, 10), (100, 100), (2000, 1000)])
    doc = _doc()
    strip = np.arange(k + 2)
    mesh = doc.blocks.new("M").add_mesh()
    with mesh.edit_data() as data:
        data.vertices = np.c_[strip // 2, strip % 2, strip % 3].tolist()
        data.faces = [(i, i + 1, i + 2) for i in range(k)]
    ref = doc.modelspace().add_blockref("M", (0, 0))
    ref.grid(size=(rows, cols), spacing=(k + 10, k + 10))  # copies apart
    path = workdir / "mesh_minsert.dxf"
    doc.saveas(path)
    total = k * rows * cols
    expect = total if total <= MAX_INSERTED else "error"
    return _case(
        "read.dxf.mesh_minsert",
        index,
        path,
        f"MESH of {k} faces, MINSERT {rows} x {cols}",
        "dxf",
        expect,
    )


def mesh_face_lie(rng, index, workdir):
    from geoml_math.adapters import write_dxf

    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1]], dtype=float)
    path = workdir / "lie.dxf"
    write_dxf(path, pts, [[0, 1, 2], [1, 3, 2]], entity="mesh", dxfversion="R2000")
    text = path.read_bytes()
    claim = rng.choice([4, 100, 2**31 - 1, 0])
    at = text.find(b"\n 93\n")
    m = re.compile(rb"\n 90\n\s*3\r?\n").search(text, at)
    text = text[: m.start()] + b"\n 90\n%d\n" % claim + text[m.end() :]
    path.write_bytes(text)
    # a size of 4 takes the next face's size as a corner: an index past the
    # mesh's vertices, or a face size that then lies: an error either way
    return _case(
        "read.dxf.mesh_face_lie",
        index,
        path,
        f"face size {claim} for 3",
        "dxf",
        "error",
    )


def many_layers(rng, index, workdir):
    from geoml_math.adapters import write_dxf

    n = rng.choice([50, 500, 2000])
    pts = np.array([[i, 0, 0] for i in range(n + 2)], dtype=float)
    pts[:, 1] = np.arange(n + 2) % 2
    tri = np.column_stack([np.arange(n), np.arange(n) + 1, np.arange(n) + 2])
    path = workdir / "layers.dxf"
    write_dxf(path, pts, tri, layers=np.array([f"L{i}" for i in range(n)]))
    return _case("read.dxf.many_layers", index, path, f"{n} one-face layers", "dxf", n)


def control_layer(rng, index, workdir):
    from geoml_math.adapters import write_dxf

    pts, tri = np.eye(3), np.array([[0, 1, 2]])
    path = workdir / "ctl.dxf"
    write_dxf(path, pts, tri, layers="LAYERX", dxfversion=rng.choice(["R12", "R2000"]))
    c = rng.choice(CONTROL)
    path.write_bytes(path.read_bytes().replace(b"LAYERX", b"L" + c + b"X"))
    return _case(
        "read.dxf.control_layer", index, path, f"layer name L{c!r}X", "dxf", None
    )


_XYZ = {b"%d" % (axis * 10 + k) for axis in (1, 2, 3) for k in range(4)}
_HOLDERS = {b"3DFACE", b"VERTEX", b"MESH"}  # entities whose 1x/2x/3x are corners


def _corner_values(lines: list[bytes]) -> list[int]:
    """Line numbers of the corner coordinates in ENTITIES (pairs aligned; an
    R12 face record, without subclass markers, is not told apart: R12 bases
    are 3DFACE only)."""
    start = next(k for k, line in enumerate(lines) if line.strip() == b"ENTITIES")
    out, kind = [], None
    for k in range(start + 1, len(lines) - 1, 2):
        code, value = lines[k].strip(), lines[k + 1].strip()
        if code == b"0":
            kind = value
            if value == b"ENDSEC":
                break
        elif code == b"100" and value == b"AcDbFaceRecord":
            kind = b"face record"  # a POLYFACE face: its 10/20/30 are dummies
        elif kind in _HOLDERS and code in _XYZ:
            out.append(k + 1)
    return out


def bad_coordinate(rng, index, workdir):
    data = rng.choice([b for b in bases("dxf") if b.lstrip()[:1].isdigit()])
    lines = data.split(b"\n")
    at = rng.choice(_corner_values(lines))
    bad = rng.choice(BAD_NUMBERS)
    old, lines[at] = lines[at], bad + (b"\r" if lines[at].endswith(b"\r") else b"")
    path = workdir / "badnum.dxf"
    path.write_bytes(b"\n".join(lines))
    return _case(
        "read.dxf.bad_coordinate",
        index,
        path,
        f"corner {old.strip()!r} on line {at + 1} -> {bad!r}",
        "dxf",
        "error",
    )


def binary_truncated(rng, index, workdir):
    doc = _doc()
    doc.modelspace().add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    path = workdir / "bin.dxf"
    doc.saveas(path, fmt="bin")
    data = path.read_bytes()
    cut = rng.randrange(22, len(data) - 1)
    path.write_bytes(data[:cut])
    return _case(
        "read.dxf.binary_truncated",
        index,
        path,
        f"binary DXF cut at {cut}",
        "dxf",
        "error",
    )


def _facet(corners, normal=b"0 0 1"):
    body = b"".join(b"vertex " + c + b"\n" for c in corners)
    return b"facet normal " + normal + b"\nouter loop\n" + body + b"endloop\nendfacet\n"


def stl_solids(rng, index, workdir):
    k = rng.randint(1, 4)
    counts = [rng.randint(1, 3) for _ in range(k)]
    text = b""
    for s, c in enumerate(counts):
        facets = b"".join(
            _facet([b"%d 0 %d" % (f, s), b"%d 1 %d" % (f, s), b"%d.5 0 %d" % (f, s)])
            for f in range(c)
        )
        text += b"solid s%d\n" % s + facets + b"endsolid s%d\n" % s
    bad = rng.choice([None, None, b"nan", b"inf", b"-inf", b"1e400", b"1e308", b"NaN"])
    expect = sum(counts)
    if bad is not None:
        text = text.replace(b"vertex 0 1 0", b"vertex 0 " + bad + b" 0", 1)
        expect = expect if bad == b"1e308" else "error"
    normal = None
    if rng.random() < 0.3:  # a malformed normal: two numbers, or words
        normal = rng.choice([b"facet normal 0 0", b"facet normal x y z"])
        text = text.replace(b"facet normal 0 0 1", normal, 1)
        expect = "error"
    path = workdir / "solids.stl"
    path.write_bytes(text)
    return _case(
        "read.stl.solids",
        index,
        path,
        f"{k} solids {counts}, corner {bad!r}, {normal!r}",
        "stl",
        expect,
    )


def stl_binary_lie(rng, index, workdir):
    n = rng.randint(1, 4)
    body = np.zeros((n, 12), dtype="<f4")
    body[:, 3:] = np.arange(9, dtype=float)
    records = b"".join(row.tobytes() + b"\0\0" for row in body)
    claim = rng.choice([n + 1, n - 1, 0, 2**32 - 1, 10**6])
    header = rng.choice([b"solid but binary".ljust(80), b"\0" * 80])
    path = workdir / "lie.stl"
    path.write_bytes(header + claim.to_bytes(4, "little") + records)
    return _case(
        "read.stl.binary_lie",
        index,
        path,
        f"{n} facets, count says {claim}",
        "stl",
        "error",
    )


def obj_indices(rng, index, workdir):
    verts = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    face, expect = rng.choice(
        [
            (b"f 1 2 3", 1),
            (b"f -1 -2 -3", 1),
            (b"f 1 2 3 4", 2),
            (b"f 1 2 3 4 1 2 3", 5),
            (b"f 0 1 2", "error"),
            (b"f 1 2 5", "error"),
            (b"f -5 1 2", "error"),
            (b"f 1 2 100000000000000000000000000000", "error"),
            (b"f 1 2", "error"),
            (b"f 1/1 2/2 3/3", 1),
            (b"f 1// 2// 3//", None),
            (b"f 1.5 2 3", "error"),
            (b"f 1 2 3\\\n 4", None),
        ]
    )
    path = workdir / "idx.obj"
    path.write_bytes(verts + face + b"\n")
    return _case("read.obj.indices", index, path, repr(face), "obj", expect)


def ply_claims(rng, index, workdir):
    nv, nf, listed = rng.choice(
        [
            (3, 1, 3),
            (10**12, 1, 3),
            (3, 10**12, 3),
            (3, 1, 255),
            (2**31, 1, 3),
            (3, 1, 0),
            (3, 1, 2),
        ]
    )
    fmt = rng.choice(["ascii", "binary_little_endian"])
    head = (
        b"ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
        b"property float z\nelement face %d\nproperty list uchar int vertex_indices\n"
        b"end_header\n" % (fmt.encode(), nv, nf)
    )
    if fmt == "ascii":
        body = b"0 0 0\n1 0 0\n0 1 0\n%d 0 1 2\n" % listed
    else:
        body = (
            np.eye(3, dtype="<f4").tobytes()
            + bytes([listed])
            + np.arange(3, dtype="<i4").tobytes()
        )
    expect = 1 if (nv, nf, listed) == (3, 1, 3) else "error"
    path = workdir / "claims.ply"
    path.write_bytes(head + body)
    return _case(
        "read.ply.claims",
        index,
        path,
        f"{fmt}: {nv} vertices, {nf} faces, list {listed}",
        "ply",
        expect,
    )


def off_claims(rng, index, workdir):
    head, faces, expect = rng.choice(
        [
            (b"OFF\n4 1 0\n", b"4 0 1 2 3\n", 2),
            (b"OFF\n4 2 0\n", b"3 0 1 2\n3 0 2 3\n", 2),
            (b"OFF\n1000000000000 1 0\n", b"3 0 1 2\n", "error"),
            (b"OFF\n4 1000000000000 0\n", b"3 0 1 2\n", "error"),
            (b"OFF\n4 1 0\n", b"1000000 0 1 2\n", "error"),
            (b"OFF\n4 1 0\n", b"3 0 1 9\n", "error"),
            (b"OFF 4 1 0\n", b"3 0 1 2\n", None),
            (b"OFF\n-4 1 0\n", b"3 0 1 2\n", "error"),
        ]
    )
    verts = b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
    path = workdir / "claims.off"
    path.write_bytes(head + verts + faces)
    return _case("read.off.claims", index, path, repr(head + faces), "off", expect)


def generators():
    """``{name: make}`` of every hostile generator, named as the target is."""
    return {
        "dxf.self_insert": self_insert,
        "dxf.deep_chain": deep_chain,
        "dxf.fan_out": fan_out,
        "dxf.minsert": minsert,
        "dxf.mesh_minsert": mesh_block_minsert,
        "dxf.mesh_face_lie": mesh_face_lie,
        "dxf.many_layers": many_layers,
        "dxf.control_layer": control_layer,
        "dxf.bad_coordinate": bad_coordinate,
        "dxf.binary_truncated": binary_truncated,
        "stl.solids": stl_solids,
        "stl.binary_lie": stl_binary_lie,
        "obj.indices": obj_indices,
        "ply.claims": ply_claims,
        "off.claims": off_claims,
    }
