"""Mesh files other than DXF (OBJ, PLY, STL, OFF) through trimesh, and safe output.

Reading keeps the file's own vertices: trimesh is asked not to process the
mesh (``process=False``) and, for OBJ, to keep the order of the ``v`` lines
(``maintain_order=True``), so nothing is merged or reordered behind the
caller's back.  An STL file stores every triangle's corners separately, so its
vertices come back unwelded (three per triangle): welding is the business of
the functions that need it.

Writing goes to a temporary file in the destination's directory which is then
renamed over the destination (:func:`os.replace`), so an interrupted or
failed write leaves either the old file or nothing, never half a file, and the
file a mesh was read from is never overwritten.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._validation import as_mesh, check_choice

__all__ = [
    "MESH_FORMATS",
    "mesh_format",
    "read_mesh",
    "write_mesh",
    "atomic_output",
    "check_not_source",
]

#: Formats read and written through trimesh, by lower-case file suffix.
MESH_FORMATS = ("obj", "ply", "stl", "off")


def mesh_format(path, format=None) -> str:
    """The lower-case format name of ``path``: its suffix unless given.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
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
    if format is not None:
        return check_choice(str(format).lower(), "format", choices)
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in choices:
        listed = ", ".join(f".{c}" for c in choices)
        raise ValueError(
            f"{os.fspath(path)}: cannot tell the mesh format from the suffix "
            f"{Path(path).suffix!r}; expected one of {listed} (or pass format=)"
        )
    return suffix


def read_mesh(path, *, format=None) -> tuple[np.ndarray, np.ndarray]:
    """Read an OBJ, PLY, STL or OFF file as ``(points, triangles)``.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    format : str, optional
        ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``; by default the suffix.

    Returns
    -------
    points : (n, 3) ndarray of float64
        The file's vertices in the file's order, none merged (an STL file has
        three per triangle).
    triangles : (m, 3) ndarray of int64
        Polygons with more corners are split by trimesh as a fan.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is empty, cannot be parsed, holds no triangle or holds
        non-finite coordinates; the message names the file.

    See Also
    --------
    write_mesh, geoml_math.adapters._dxf.read_dxf

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> text = "v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nv 9 9 9\\nf 1 2 3\\n"
    >>> _ = (d / "t.obj").write_text(text)
    >>> points, triangles = read_mesh(d / "t.obj")
    >>> points.shape, triangles.tolist()
    ((4, 3), [[0, 1, 2]])
    """
    path = Path(path)
    fmt = mesh_format(path, format)
    if fmt == "dxf":
        raise ValueError(f"{path}: read DXF files with read_dxf, not read_mesh")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise ValueError(f"{path}: the file is empty (0 bytes)")
    import trimesh

    kwargs = {"maintain_order": True} if fmt == "obj" else {}
    try:
        mesh = trimesh.load(
            str(path), file_type=fmt, process=False, force="mesh", **kwargs
        )
    except Exception as exc:  # trimesh raises many kinds on bad input
        raise ValueError(
            f"{path}: could not be read as {fmt.upper()} ({type(exc).__name__}: {exc})"
        ) from exc
    points = getattr(mesh, "vertices", None)
    faces = getattr(mesh, "faces", None)
    if points is None or faces is None or len(faces) == 0:
        raise ValueError(f"{path}: holds no triangles (read as {fmt.upper()})")
    points = np.array(points, dtype=FLOAT)
    triangles = np.array(faces, dtype=INDEX)
    try:
        points, triangles = as_mesh(points, triangles)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return points, triangles


def check_not_source(path, source) -> None:
    """Refuse to write ``path`` when it is the file ``source`` was read from."""
    if source is None:
        return
    out, src = Path(path), Path(source)
    same = out.resolve() == src.resolve()
    if not same and out.exists() and src.exists():
        same = os.path.samefile(out, src)
    if same:
        raise ValueError(
            f"{out}: refusing to overwrite the input file; write to another path"
        )


@contextlib.contextmanager
def atomic_output(path, *, source=None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    Parameters
    ----------
    path : str or os.PathLike
        The destination.
    source : str or os.PathLike, optional
        The file the data was read from, which must not be overwritten.

    Yields
    ------
    tmp : pathlib.Path
        Write here.  It is removed if the block raises, and renamed to
        ``path`` (atomically, :func:`os.replace`) if it does not.
    """
    path = Path(path)
    check_not_source(path, source)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise FileNotFoundError(f"{path}: the directory {directory} does not exist")
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=".part" + path.suffix, dir=directory
    )
    os.close(fd)
    tmp = Path(tmp)
    # mkstemp makes the file private (0600); give the output the permissions
    # a plain open() would: those of the file it replaces, else the umask's.
    try:
        mode = path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    os.chmod(tmp, mode)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_mesh(path, points, triangles, *, format=None, source=None) -> Path:
    """Write ``(points, triangles)`` as OBJ, PLY, STL or OFF, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The destination; replaced only once the whole file is written.
    points : (n, 3) array_like
        Vertex coordinates, written in order (STL stores corners per triangle).
        PLY is written binary with float64 coordinates; STL binary when
        float32 holds the coordinates exactly, else ASCII with every digit
        (binary STL is float32: half-metre steps at mine-grid coordinates).
    triangles : (m, 3) array_like of int
        Vertex indices.
    format : str, optional
        ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``; by default the suffix.
    source : str or os.PathLike, optional
        The file the mesh was read from: writing over it raises ValueError.

    Returns
    -------
    path : pathlib.Path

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
    points, triangles = as_mesh(points, triangles)
    fmt = mesh_format(path, format)
    if fmt == "dxf":
        raise ValueError(f"{os.fspath(path)}: write DXF files with write_dxf")
    with atomic_output(path, source=source) as tmp:
        with open(tmp, "wb") as stream:
            if fmt == "ply":
                _write_ply(stream, points, triangles)
            else:
                _export_trimesh(stream, points, triangles, fmt)
    return Path(path)


def _write_ply(stream, points: np.ndarray, triangles: np.ndarray) -> None:
    """Binary little-endian PLY with float64 vertices (trimesh writes float32)."""
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment written by geoml-math\n"
        f"element vertex {points.shape[0]}\n"
        "property double x\nproperty double y\nproperty double z\n"
        f"element face {triangles.shape[0]}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    stream.write(header.encode("ascii"))
    stream.write(np.ascontiguousarray(points, dtype="<f8").tobytes())
    face = np.zeros(triangles.shape[0], dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"] = 3
    face["i"] = triangles
    stream.write(face.tobytes())


def _export_trimesh(stream, points, triangles, fmt: str) -> None:
    import trimesh

    mesh = trimesh.Trimesh(
        vertices=points, faces=triangles, process=False, validate=False
    )
    if fmt == "stl" and not np.array_equal(points.astype(np.float32), points):
        # Binary STL is float32: 0.5 m steps at mine-grid coordinates.
        # Such coordinates go out as ASCII STL, which keeps every digit.
        stream.write(trimesh.exchange.stl.export_stl_ascii(mesh).encode("ascii"))
        return
    mesh.export(file_obj=stream, file_type=fmt)
