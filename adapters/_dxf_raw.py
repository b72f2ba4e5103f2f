"""A DXF file below ezdxf's entities: its bytes checked, parsed, and scanned.

:func:`sniff_dxf` refuses what is not DXF (empty, another format, truncated)
before ezdxf sees it; :func:`parse_dxf` loads the document, with ezdxf's
recovering loader when the plain one finds the structure broken; and the raw
MESH scanner reads what ezdxf's MESH entity hides: the vertex count a MESH
claims (:func:`mesh_vertex_claims`) and the face indices ezdxf cannot store.
:func:`entity_label` and :func:`check_indices` word the errors that name an
entity.
"""

from __future__ import annotations

import io
import struct
import threading
from pathlib import Path

__all__ = [
    "sniff_dxf",
    "parse_dxf",
    "mesh_vertex_claims",
    "entity_label",
    "check_indices",
]

_BINARY_SENTINEL = b"AutoCAD Binary DXF\r\n\x1a\x00"


def sniff_dxf(path: Path, content: bytes) -> bool:
    """Check ``content`` looks like DXF; return True for binary DXF."""
    if not content or content.isspace():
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
    tail = content[-4096:].rstrip().rsplit(b"\n", 1)[-1].strip()
    if tail != b"EOF":
        raise ValueError(
            f"{path}: is truncated: a DXF file ends with the EOF marker but this "
            f"one ends with {tail[:40].decode('latin-1')!r}"
        )
    return False


def parse_dxf(path: Path, content: bytes, binary: bool, progress):
    """The document in ``content``; ValueError naming ``path`` on failure.

    ezdxf's plain loader first (a third faster), its recovering loader when
    the plain one finds the structure broken.
    """
    from ._ezdxf import ezdxf_module

    ezdxf = ezdxf_module()
    from ezdxf import recover
    from ezdxf.filemanagement import dxf_file_info
    from ezdxf.lldxf.const import DXFError

    if binary:  # the recovering reader takes ASCII only
        try:
            return ezdxf.readfile(path)
        except (  # struct.error, IndexError: a truncated binary file
            DXFError,
            OSError,
            UnicodeDecodeError,
            ValueError,
            OverflowError,
            struct.error,
            IndexError,
            StopIteration,
            AssertionError,
            KeyError,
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
    # StopIteration, AssertionError, KeyError, AttributeError: what ezdxf's
    # loaders let out of a broken structure (a missing TABLE marker, swapped
    # group pairs)
    errors = (
        DXFError,
        UnicodeDecodeError,
        ValueError,
        TypeError,
        IndexError,
        OverflowError,
        StopIteration,
        AssertionError,
        KeyError,
        AttributeError,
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
    (``(faces, problem)``, see :func:`_raw_faces`) are read only when asked
    for, else None.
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
                face_list, j = _raw_faces(lines, j + 2, n, value)
                continue
            j += 2
        yield handle, layer, claim, held, face_list
        i = j


def _raw_faces(lines: list[bytes], k: int, n: int, count: bytes):
    """A MESH's face list from its ``90`` tags at line ``k``: ``((faces,
    problem), next line)``.

    ``count`` is the group code 93 value, the number of ``90`` tags (each
    face's size, then its indices).  ``problem`` is None, or the first lie
    told, in words: a size below 3, a size claiming more corners than tags
    follow (bounded by the tags present, never allocated), or sizes that do
    not add up to the count.  ``faces`` holds the faces read before it.
    """
    values = []
    try:
        while k < n and lines[k] == b"90":
            values.append(int(lines[k + 1]))
            k += 2
    except ValueError:  # not an integer: the loader said so
        pass
    faces: list[list[int]] = []
    at, problem = 0, None
    while at < len(values):
        size, left = values[at], len(values) - at - 1
        if size > left:
            problem = (
                f"face {len(faces)}'s size tag (group code 90) claims {size} "
                f"corners but {left} follow"
            )
            break
        if size < 3:
            problem = (
                f"face {len(faces)}'s size tag (group code 90) is {size}, where "
                "a face has 3 corners or more"
            )
            break
        faces.append(values[at + 1 : at + 1 + size])
        at += 1 + size
    try:
        claimed = int(count)
    except ValueError:
        claimed = None
    if problem is None and claimed is not None and claimed != len(values):
        problem = (
            f"its face list (group code 93) counts {claimed} items but "
            f"{len(values)} follow (group code 90)"
        )
    return (faces, problem), k


def mesh_vertex_claims(content: bytes) -> dict[str, tuple]:
    """Per MESH handle: (vertex count the entity claims or None, vertices it
    lists, and None or, in words, the first lie its face list (group codes
    93 and 90) tells: a face size below 3, beyond the tags that follow, or
    sizes not adding up to the count)."""
    out = {}
    for handle, _, claim, held, faces in _raw_meshes(content, faces=True):
        problem = faces[1] if faces is not None else None
        out[handle.upper()] = (claim, held, problem)
    return out


def _check_mesh_face_indices(path: Path, content: bytes) -> None:
    """ValueError naming the first MESH whose face lists a vertex it lacks.

    For the load ezdxf fails on a negative MESH face index; returns quietly
    when the raw faces show nothing wrong.
    """
    for handle, layer, _, held, face_list in _raw_meshes(content, faces=True):
        faces = face_list[0] if face_list is not None else []
        if faces:
            check_indices(path, entity_label("MESH", handle, layer), faces, held)


def entity_label(kind: str, handle: str, layer: str) -> str:
    """How an error names an entity: ``MESH #2F on layer 'ore'``."""
    return f"{kind} #{handle} on layer {layer!r}"


def check_indices(path, what, face_idx, n_vertices) -> None:
    """ValueError naming ``what`` when a face indexes a vertex it lacks."""
    bad = [(k, i) for k, f in enumerate(face_idx) for i in f if not 0 <= i < n_vertices]
    if bad:
        k, i = bad[0]
        raise ValueError(
            f"{path}: {what}: face {k} indexes vertex {i} but the entity holds "
            f"{n_vertices} vertices (indices 0..{n_vertices - 1}); "
            f"{len(bad)} such index(es) in all"
        )
