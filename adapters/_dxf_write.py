"""DXF mesh entities written as text, without an ezdxf entity per face.

ezdxf writes the document around the entities (HEADER, TABLES, BLOCKS,
OBJECTS: :func:`skeleton`), with its handle seed moved past the handles the
entities take; the ENTITIES section is formatted here, every coordinate with
``repr`` (the shortest decimal that reads back as the same float64), each
distinct point formatted once, all of a group's tags in one ``%`` operation.
The tags are those ezdxf writes for the same entity and DXF version
(3DFACE; MESH; POLYFACE as a POLYLINE with its VERTEX records and a SEQEND).
"""

from __future__ import annotations

import io

import numpy as np

__all__ = ["VERSIONS", "check_version", "check_layer_names", "skeleton", "entities"]

#: The DXF versions written, by name and by $ACADVER.
VERSIONS = {
    "R12": "AC1009",
    "R2000": "AC1015",
    "R2004": "AC1018",
    "R2007": "AC1021",
    "R2010": "AC1024",
    "R2013": "AC1027",
    "R2018": "AC1032",
}


def check_version(dxfversion, kinds) -> str:
    """``dxfversion`` as a name ezdxf takes; ValueError naming it if it is
    none of :data:`VERSIONS` (or their ``AC10xx`` codes), or R12 with MESH."""
    codes = {v: k for k, v in VERSIONS.items()}
    if not isinstance(dxfversion, str) or (
        dxfversion.upper() not in VERSIONS and dxfversion.upper() not in codes
    ):
        raise ValueError(
            f"dxfversion must be one of {', '.join(map(repr, VERSIONS))} (or "
            f"their $ACADVER codes AC1009..AC1032), got {dxfversion!r}"
        )
    name = codes.get(dxfversion.upper(), dxfversion.upper())
    if name == "R12" and "mesh" in kinds:
        raise ValueError(
            "dxfversion 'R12' has no MESH entity (MESH needs R2000 or later): "
            "write entity='3dface' or 'polyface', or dxfversion='R2000' or later"
        )
    return name


def check_layer_names(names) -> None:
    """ValueError for a layer name that is not a non-empty string of
    printable characters ezdxf takes (a line break would inject tags)."""
    from ._ezdxf import ezdxf_module

    ezdxf_module()
    from ezdxf.lldxf.validator import is_valid_layer_name

    for name in names:
        if not isinstance(name, str) or not name:
            raise ValueError(f"layers must be non-empty strings, got {name!r}")
        if any(ord(c) < 32 or ord(c) == 127 for c in name):
            raise ValueError(
                f"layers: {name!r} holds a control character (a line break "
                "or the like), which no DXF layer name may hold"
            )
        if not is_valid_layer_name(name):
            raise ValueError(
                f"layers: {name!r} is not a valid DXF layer name (it may not "
                'hold any of <>/\\":;?*|=`)'
            )


def skeleton(dxfversion: str, layers, handles: int):
    """ezdxf's text of an empty document holding ``layers`` whose handle
    seed is ``handles`` past its own; returns ``(head, tail, first handle,
    modelspace owner handle, encoding)``, the entities going between head
    and tail."""
    from ._ezdxf import ezdxf_module

    ezdxf = ezdxf_module()

    doc = ezdxf.new(dxfversion)
    for layer in layers:
        if layer not in doc.layers:
            doc.layers.add(layer)
    first = int(str(doc.entitydb.handles), 16)
    doc.entitydb.handles.reset(f"{first + handles:X}")
    owner = doc.modelspace().layout_key
    stream = io.StringIO()
    doc.write(stream)
    text = stream.getvalue()
    marker = "  0\nSECTION\n  2\nENTITIES\n"
    at = text.index(marker) + len(marker)
    return text[:at], text[at:], first, owner, doc.output_encoding


def _fmt(points: np.ndarray) -> np.ndarray:
    """(n, 3) object array: each coordinate as ``repr`` writes it."""
    flat = list(map(repr, points.ravel().tolist()))
    return np.array(flat, dtype=object).reshape(points.shape)


def _esc(s: str) -> str:
    return s.replace("%", "%%")


def _entity_head(kind: str, layer: str, r12: bool, owner: str, sub: str) -> str:
    if r12:
        return f"  0\n{kind}\n  5\n%s\n  8\n{_esc(layer)}\n"
    return (
        f"  0\n{kind}\n  5\n%s\n330\n{owner}\n100\nAcDbEntity\n  8\n{_esc(layer)}\n"
        + (f"100\n{sub}\n" if sub else "")
    )


def handles_needed(kind: str, n_points: int, n_tri: int) -> int:
    """The handles a group of ``n_tri`` triangles on ``n_points`` takes."""
    if kind == "3dface":
        return n_tri
    if kind == "mesh":
        return 1
    return n_points + n_tri + 2  # POLYLINE, its VERTEXes, SEQEND


def entities(kind, points, tris, layer, r12, owner, handle) -> str:
    """The ENTITIES text of one group: ``tris`` (m, 3) indexing ``points``,
    as 3DFACEs, one MESH or one POLYFACE, handles from ``handle`` on."""
    if kind == "3dface":
        return _faces(points, tris, layer, r12, owner, handle)
    if kind == "mesh":
        return _mesh(points, tris, layer, owner, handle)
    return _polyface(points, tris, layer, r12, owner, handle)


def _faces(points, tris, layer, r12, owner, handle) -> str:
    m = len(tris)
    record = _entity_head("3DFACE", layer, r12, owner, "AcDbFace") + "".join(
        f" {10 + k}\n%s\n {20 + k}\n%s\n {30 + k}\n%s\n" for k in range(4)
    )
    s = _fmt(points)
    items = np.empty((m, 13), dtype=object)
    items[:, 0] = [f"{h:X}" for h in range(handle, handle + m)]
    corners = s[tris[:, [0, 1, 2, 2]]].reshape(m, 12)  # the fourth repeats
    items[:, 1:] = corners
    return (record * m) % tuple(items.ravel().tolist())


def _mesh(points, tris, layer, owner, handle) -> str:
    head = _entity_head("MESH", layer, False, owner, "AcDbSubDMesh") % f"{handle:X}"
    head += f" 71\n2\n 72\n0\n 91\n0\n 92\n{len(points)}\n"
    verts = (" 10\n%s\n 20\n%s\n 30\n%s\n" * len(points)) % tuple(
        _fmt(points).ravel().tolist()
    )
    faces = np.empty((len(tris), 4), dtype=np.int64)
    faces[:, 0] = 3
    faces[:, 1:] = tris
    listed = (" 90\n%d\n" * faces.size) % tuple(faces.ravel().tolist())
    return head + verts + f" 93\n{faces.size}\n" + listed + " 94\n0\n 95\n0\n 90\n0\n"


def _polyface(points, tris, layer, r12, owner, handle) -> str:
    n, m = len(points), len(tris)
    me = f"{handle:X}"
    head = _entity_head("POLYLINE", layer, r12, owner, "AcDbPolyFaceMesh") % me
    head += f" 66\n1\n 10\n0.0\n 20\n0.0\n 30\n0.0\n 70\n64\n 71\n{n}\n 72\n{m}\n"
    vsub = "" if r12 else "AcDbVertex\n100\nAcDbPolyFaceMeshVertex"
    vrec = _entity_head("VERTEX", layer, r12, owner, vsub)
    vrec += " 10\n%s\n 20\n%s\n 30\n%s\n 70\n192\n"
    items = np.empty((n, 4), dtype=object)
    items[:, 0] = [f"{h:X}" for h in range(handle + 1, handle + 1 + n)]
    items[:, 1:] = _fmt(points)
    verts = (vrec * n) % tuple(items.ravel().tolist())
    fsub = "" if r12 else "AcDbFaceRecord"
    frec = _entity_head("VERTEX", layer, r12, owner, fsub)
    frec += " 10\n0.0\n 20\n0.0\n 30\n0.0\n 70\n128\n 71\n%d\n 72\n%d\n 73\n%d\n"
    fitems = np.empty((m, 4), dtype=object)
    fitems[:, 0] = [f"{h:X}" for h in range(handle + 1 + n, handle + 1 + n + m)]
    fitems[:, 1:] = (tris + 1).tolist()
    faces = (frec * m) % tuple(fitems.ravel().tolist())
    end = _entity_head("SEQEND", layer, r12, me, "") % f"{handle + 1 + n + m:X}"
    return head + verts + faces + end
