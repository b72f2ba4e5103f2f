"""Mesh files other than DXF (OBJ, PLY, STL, OFF): reading and writing.

Reading keeps the file's own vertices and faces, so nothing is merged or
reordered behind the caller's back.  OBJ, PLY and OFF are parsed here (in
:mod:`._obj`, :mod:`._ply` and :mod:`._off`, sharing :mod:`._text`): every
vertex of the file becomes a point, in the file's order (unused ones too),
and every face its triangles, in the file's order, a polygon split in place
as a fan from its first corner (trimesh's loaders split an OBJ by material
and copy the vertices of each part, and put the triangles of a PLY or OFF
file's polygons after all of its triangles).  STL, binary and ASCII, is
parsed in :mod:`._stl`: an STL file stores every triangle's corners
separately, so its vertices come back unwelded (three per triangle, whatever
the version of any other library); welding is the business of the functions
that need it.

The text formats are read with NumPy, not line by line in Python: the bytes
are split into tokens and lines once, and all numbers of a kind are parsed in
one call.  An OBJ file with anything unusual (a continued line, odd
whitespace) goes through a plain line-by-line reader, which gives the same
result, errors included.

Writing keeps every coordinate to the last bit of its float64: OBJ and OFF
(written in :mod:`._obj` and :mod:`._off`) with the shortest decimal that
reads back as the same float64 (Python's ``repr``), PLY (:mod:`._ply`)
binary with float64 coordinates, and STL (:mod:`._stl`) binary when float32
holds the coordinates exactly, else ASCII with every digit.  Paths are
checked and files written through :mod:`._paths`: the file goes to a
temporary file in the destination's directory which is then renamed over
the destination (:func:`os.replace`), so an interrupted or failed write
leaves either the old file or nothing, never half a file; a symbolic link
is written through, special files are refused, and the file a mesh was read
from is never overwritten.
"""

from __future__ import annotations

from pathlib import Path

from geoml_math._typing import ArrayLike, FloatArray, IntArray, MeshLike, PathArg
from geoml_math._validation import as_mesh, check_choice

from ._convert import mesh_pair
from ._obj import read_obj, write_obj
from ._off import read_off, write_off
from ._paths import (
    atomic_output,
    check_not_source,
    checked_input,
    checked_path,
    named_os_error,
    os_reason,
)
from ._ply import read_ply, write_ply
from ._stl import read_stl, write_stl

__all__ = [
    "MESH_FORMATS",
    "mesh_format",
    "read_mesh",
    "write_mesh",
    # at home in ._paths, named here for the writers that import them from here
    "atomic_output",
    "check_not_source",
]

#: Formats read and written by :func:`read_mesh` / :func:`write_mesh`, by
#: lower-case file suffix.
MESH_FORMATS = ("obj", "ply", "stl", "off")


def mesh_format(path: PathArg, format: str | None = None) -> str:
    """The lower-case format name of ``path``: its suffix unless given.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The file (see :func:`._paths.checked_path`).
    format : str, optional
        One of ``"obj"``, ``"ply"``, ``"stl"``, ``"off"`` or ``"dxf"``,
        overriding the suffix.

    Returns
    -------
    format : str

    Examples
    --------
    >>> mesh_format("pit/shell.STL")
    'stl'
    >>> mesh_format("shell.txt", "obj")
    'obj'
    """
    choices = (*MESH_FORMATS, "dxf")
    path = checked_path(path, "path")
    if format is not None:
        return check_choice(str(format).lower(), "format", choices)
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in choices:
        listed = ", ".join(f".{c}" for c in choices)
        raise ValueError(
            f"{path}: cannot tell the mesh format from the suffix "
            f"{path.suffix!r}; expected one of {listed} (or pass format=)"
        )
    return suffix


def read_mesh(
    path: PathArg, *, format: str | None = None
) -> tuple[FloatArray, IntArray]:
    """Read an OBJ, PLY, STL or OFF file as ``(points, triangles)``.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The file: a regular file (or a symbolic link to one).  Bytes are
        decoded as the operating system decodes names (:func:`os.fsdecode`),
        so a name that is not UTF-8 is read as itself.
    format : str, optional
        ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``; by default the suffix.

    Returns
    -------
    points : (n, 3) ndarray of float64
        The file's vertices in the file's order, none merged or dropped (an
        STL file has three per triangle).  For OBJ, one point per ``v`` line,
        its first three numbers (a weight or colour after them is ignored);
        for PLY, the ``x``, ``y`` and ``z`` of the ``vertex`` element as
        their declared type holds them (``float`` is float32), other
        properties ignored; for OFF, the first three numbers of each vertex
        line (colours or normals after them are ignored).
    triangles : (m, 3) ndarray of int64
        Indices into ``points``.  For OBJ, PLY and OFF, the faces in the
        file's order, a polygon split in place as a fan: the face
        ``a b c d ...`` gives ``(a, b, c), (a, c, d), ...``.  For STL,
        ``[[0, 1, 2], [3, 4, 5], ...]``: the facets in the file's order.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If ``path`` holds a NUL byte (the message names the argument) or is
        a directory, FIFO, device or other special file; if the file is
        empty, cannot be parsed, holds no triangle, a face with fewer than
        three corners, non-finite coordinates or a face index with no
        vertex; the message names the file (and the line for OBJ and OFF,
        the face for PLY).
    OSError
        If the file cannot be read (e.g. PermissionError), naming it.

    See Also
    --------
    write_mesh, geoml_math.adapters._dxf.read_dxf

    Notes
    -----
    OBJ: only ``v`` and ``f`` lines are used: an ``f`` corner may be ``a``,
    ``a/t``, ``a//n`` or ``a/t/n`` (only ``a`` is kept), positive indices
    count from 1 and negative ones back from the last ``v`` line above the
    face.  ``usemtl``, ``mtllib``, ``g``, ``o``, ``s``, ``vt``, ``vn``, lines
    and curves are ignored, text from ``#`` to the end of a line is a
    comment, a line ending with ``\\`` (outside a comment) continues on the
    next, and a UTF-8 byte-order mark is skipped.  A face index with no
    vertex (0, beyond the last ``v`` line, or negative beyond the first)
    raises ValueError naming the line.

    PLY: ASCII, binary little- and big-endian.  The ``vertex`` element needs
    scalar ``x``, ``y`` and ``z`` properties (of any type, among any others);
    the ``face`` element a list property ``vertex_indices`` (or
    ``vertex_index``) of integers counting from 0.  Other elements and
    properties are skipped.  An ASCII file is read one element row a line
    (as every writer writes it) or, failing that, as one stream of numbers.

    OFF: an optional header keyword (``OFF``, ``COFF``, ``NOFF``, ``STOFF``,
    ...; ``4OFF``, ``nOFF`` and binary OFF are refused), a line
    ``vertices faces [edges]``, one vertex a line (numbers after the first
    three are ignored) and one face a line: its corner count, the corners
    counting from 0, and optionally a colour.  Text from ``#`` to the end of
    a line is a comment; blank lines are skipped.

    STL: binary (float32 corners, converted exactly) or ASCII (decimals
    parsed as Python's ``float()`` parses them), told apart by the size a
    binary file's header promises (a binary header may start with
    ``solid``); an ASCII file may hold several ``solid ... endsolid``
    blocks, read one after the other into one mesh.  Each facet gives its
    three corners in the file's order.  Normals are ignored (they must
    parse as numbers in ASCII, but may be anything, NaN included); a facet
    with a NaN or infinite corner raises ValueError naming the line or the
    facet, it is never dropped.  See :func:`._stl.read_stl`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> text = "v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nv 9 9 9\\nf 1 2 3\\n"
    >>> _ = (d / "t.obj").write_text(text)
    >>> points, triangles = read_mesh(d / "t.obj")
    >>> points.shape, triangles.tolist()
    ((4, 3), [[0, 1, 2]])

    Materials, groups and objects neither copy vertices nor reorder faces:

    >>> text = "v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nv 1 1 0\\nusemtl a\\nf 1 2 3\\n"
    >>> text += "usemtl b\\nf 2 4 3\\nusemtl a\\nf -1 -3 -4 -2\\n"
    >>> _ = (d / "m.obj").write_text(text)
    >>> points, triangles = read_mesh(d / "m.obj")
    >>> points.shape, triangles.tolist()
    ((4, 3), [[0, 1, 2], [1, 3, 2], [3, 1, 0], [3, 0, 2]])

    An OFF file's quad stays where it is, fanned in place:

    >>> text = "OFF\\n5 3 0\\n0 0 0\\n1 0 0\\n1 1 0\\n0 1 0\\n2 2 0\\n"
    >>> text += "3 0 1 2\\n4 0 1 2 3\\n3 1 4 2\\n"
    >>> _ = (d / "q.off").write_text(text)
    >>> read_mesh(d / "q.off")[1].tolist()
    [[0, 1, 2], [0, 1, 2], [0, 2, 3], [1, 4, 2]]
    """
    path = checked_path(path, "path")
    fmt = mesh_format(path, format)
    if fmt == "dxf":
        raise ValueError(f"{path}: read DXF files with read_dxf, not read_mesh")
    if checked_input(path).stat().st_size == 0:
        raise ValueError(f"{path}: the file is empty (0 bytes)")
    reader = {"obj": read_obj, "ply": read_ply, "off": read_off}.get(fmt, read_stl)
    try:
        points, triangles = reader(path)
    except OSError as exc:
        if exc.errno is None:
            raise
        raise named_os_error(exc, f"{path}: cannot be read ({os_reason(exc)})") from exc
    if len(triangles) == 0:
        raise ValueError(f"{path}: holds no triangles (read as {fmt.upper()})")
    try:
        points, triangles = as_mesh(points, triangles)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return points, triangles


def write_mesh(
    path: PathArg,
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    format: str | None = None,
    source: PathArg | None = None,
) -> Path:
    """Write ``(points, triangles)`` as OBJ, PLY, STL or OFF, atomically.

    Parameters
    ----------
    path : str, bytes or os.PathLike
        The destination; replaced only once the whole file is written (to a
        temporary file with a short unique name beside it, then renamed, so
        any name the file system allows works, 255 bytes included).  A
        symbolic link is written through: the file it points to is replaced
        and the link kept (a dangling link's target is created, as
        :func:`open` would).  A directory, FIFO, device (``/dev/null``) or
        socket is refused.
    points : (n, 3) array_like, or a mesh
        Vertex coordinates, written in order (STL stores corners per triangle)
        so that reading the file back gives the same float64 values, bit for
        bit.  OBJ and OFF are text with the shortest decimal that reads back
        as the same float64 (``repr``, up to 17 significant digits); PLY is
        binary with float64 coordinates; STL binary when float32 holds the
        coordinates exactly, else ASCII with every digit (binary STL is
        float32: half-metre steps at mine-grid coordinates).  Or the whole
        surface (a Trimesh, a PolyData, a ``read_dxf`` result, a ``(points,
        triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    format : str, optional
        ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``; by default the suffix.
    source : str, bytes or os.PathLike, optional
        The file the mesh was read from: writing over it, by any name (a
        symbolic or hard link to it included), raises ValueError.

    Returns
    -------
    path : pathlib.Path

    Raises
    ------
    ValueError
        If ``path`` is ``source``, not a regular file, holds a NUL byte
        (as may ``source``; the message names the argument), or the mesh is
        not valid.
    FileNotFoundError
        If the destination's directory does not exist.
    OSError
        If the write fails (permission denied, disk full, ...): the message
        names ``path`` and the reason; the temporary file is removed and the
        destination left as it was.  See :func:`._paths.atomic_output`.

    See Also
    --------
    read_mesh, geoml_math.adapters._dxf.write_dxf

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "tri.ply"
    >>> _ = write_mesh(out, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> read_mesh(out)[1].tolist()
    [[0, 1, 2]]
    """
    points, triangles = mesh_pair(points, triangles)
    path = checked_path(path, "path")
    fmt = mesh_format(path, format)
    if fmt == "dxf":
        raise ValueError(f"{path}: write DXF files with write_dxf")
    with atomic_output(path, source=source) as tmp:
        with open(tmp, "wb") as stream:
            if fmt == "ply":
                write_ply(stream, points, triangles)
            elif fmt == "obj":
                write_obj(stream, points, triangles)
            elif fmt == "off":
                write_off(stream, points, triangles)
            else:
                write_stl(stream, points, triangles)
    return path
