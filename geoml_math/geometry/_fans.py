"""Faces of any corner count split into triangles: fan triangulation.

A DXF 3DFACE has four corners and a MESH face may have more; a fan from
each face's first corner is the standard split.  The face-by-face reading of
ragged input (lists of lists, generators) lives here too, with the checks
that name the first bad face.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Sequence
from itertools import chain
from typing import Any

import numpy as np

from geoml_math._numeric import INDEX
from geoml_math._triangles import fan_rows
from geoml_math._typing import ArrayLike, IntArray

__all__ = ["fan_triangulation"]


def _check_index_dtype(arr: np.ndarray, name: str) -> None:
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(
            f"{name} must hold integer vertex indices, got dtype {arr.dtype}"
        )


_INDEX_MAX = int(np.iinfo(INDEX).max)


def _too_large(face: int, value: int) -> ValueError:
    return ValueError(
        f"faces hold an index too large for int64 (first at face {face}: {int(value)})"
    )


def _flatten_faces(faces: Any) -> tuple[np.ndarray, np.ndarray]:
    """Ragged faces as (flat int64 indices, (f,) lengths)."""
    sizes: list[int] = []
    for i, entry in enumerate(faces):
        if isinstance(entry, (str, bytes)) or not hasattr(entry, "__len__"):
            raise TypeError(
                f"faces[{i}] must be a sequence of vertex indices, "
                f"got {type(entry).__name__}"
            )
        sizes.append(len(entry))
    lengths = np.asarray(sizes, dtype=INDEX)
    if lengths.size == 0:
        return np.zeros(0, dtype=INDEX), lengths
    items = list(chain.from_iterable(faces))
    try:
        flat = np.asarray(items)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"faces could not be read as vertex indices: {exc}") from None
    if flat.ndim != 1:
        raise ValueError(
            "faces must be sequences of single vertex indices, got nested "
            f"entries of shape {flat.shape[1:]}"
        )
    ends = np.cumsum(lengths)
    if flat.size and (flat.dtype == bool or not np.issubdtype(flat.dtype, np.integer)):
        bad = next(
            (
                i
                for i, v in enumerate(items)
                if isinstance(v, (bool, np.bool_))
                or not isinstance(v, (numbers.Integral, np.integer))
            ),
            None,
        )
        if bad is not None:
            face = int(np.searchsorted(ends, bad, side="right"))
            raise TypeError(
                f"faces must hold integer vertex indices, but faces[{face}] holds "
                f"{items[bad]!r}"
            )
        # All integers, yet no integer dtype holds them all: some lie beyond
        # int64 (NumPy then falls back to float64 or object).
        big = next((i for i, v in enumerate(items) if int(v) > _INDEX_MAX), None)
        if big is not None:
            face = int(np.searchsorted(ends, big, side="right"))
            raise _too_large(face, items[big])
        neg = next((i for i, v in enumerate(items) if int(v) < 0), None)
        if neg is not None:
            face = int(np.searchsorted(ends, neg, side="right"))
            raise ValueError(f"faces hold a negative index (first at face {face})")
        raise TypeError(  # not expected: integers NumPy could not type
            f"faces must hold integer vertex indices, got dtype {flat.dtype}"
        )
    if flat.size and flat.dtype.kind == "u" and flat.max() > _INDEX_MAX:
        big = int(np.argmax(flat > _INDEX_MAX))
        face = int(np.searchsorted(ends, big, side="right"))
        raise _too_large(face, flat[big])
    return flat.astype(INDEX, copy=False), lengths


def fan_triangulation(faces: ArrayLike | Iterable[Sequence[int]]) -> IntArray:
    """Splits faces, given as vertex indices, into triangles.

    A DXF 3DFACE has four corners and a MESH face may have more, neither of
    which a triangulated surface has room for. A fan from the first corner
    is the standard split, and is exact for the convex faces a triangulated
    surface is made of.

    Parameters
    ----------
    faces : (f, k) array_like of int, or iterable of sequences of int
        One sequence of vertex indices per face, of any length of at least 3;
        a ragged list of lists is accepted, and so is a generator of faces
        (read once).

    Returns
    -------
    triangles : (n, 3) ndarray of int64
        Face ``(f0, f1, ..., fk)`` becomes ``(f0, f1, f2), (f0, f2, f3), ...,
        (f0, fk-1, fk)``; the triangles of each face are consecutive and the
        faces keep their order. Triangle input comes back as an (n, 3) copy;
        no faces (zero rows) give a (0, 3) array.

    Raises
    ------
    ValueError
        A face with fewer than three indices (none at all included), a
        negative index, or one too large for int64.
    TypeError
        Indices that are not integers.

    See Also
    --------
    weld

    Notes
    -----
    Repeated corners are kept as given (a DXF 3DFACE whose fourth corner
    repeats its third gives one degenerate triangle): dropping those is
    ``drop_degenerate_faces``' business.

    Examples
    --------
    >>> from geoml_math.geometry import fan_triangulation
    >>> fan_triangulation([[0, 1, 2, 3], [4, 5, 6]]).tolist()
    [[0, 1, 2], [0, 2, 3], [4, 5, 6]]
    """
    rows: Any = faces  # read as whatever it turns out to be
    if isinstance(rows, (str, bytes)) or rows is None:
        raise TypeError(f"faces must be a sequence of faces, got {type(rows).__name__}")
    if (
        not isinstance(rows, np.ndarray)
        and not hasattr(rows, "__array__")
        and not hasattr(rows, "__len__")
        and hasattr(rows, "__iter__")
    ):
        rows = list(rows)  # a generator or iterator: read it once
    arr = None
    if isinstance(rows, np.ndarray) and rows.dtype != object:
        arr = rows
    else:
        try:
            arr = np.asarray(rows)
        except ValueError:  # ragged: NumPy refuses to build the array
            arr = None
        if arr is not None and (
            arr.dtype == object
            # Lists of non-integers, or of integers beyond int64 (which NumPy
            # reads as float64): the face-by-face reading says which.
            or (arr.ndim == 2 and arr.size and arr.dtype.kind not in "iu")
        ):
            arr = None
    if arr is not None and arr.ndim >= 1 and arr.shape[0] == 0:
        return np.zeros((0, 3), dtype=INDEX)
    if arr is not None:
        if arr.ndim != 2:
            raise ValueError(
                "faces must be an (f, k) array or a list of faces, "
                f"got shape {arr.shape}"
            )
        if arr.size:  # with no indices at all the dtype says nothing
            _check_index_dtype(arr, "faces")
        if arr.shape[1] < 3:
            raise ValueError(
                f"faces must have at least 3 indices each, but faces[0] has "
                f"{arr.shape[1]} (faces has shape {arr.shape})"
            )
        if arr.dtype.kind == "u" and arr.max() > _INDEX_MAX:
            row = int(np.flatnonzero((arr > _INDEX_MAX).any(axis=1))[0])
            raise _too_large(row, arr[row].max())
        arr = arr.astype(INDEX, copy=False)
        if arr.size and arr.min() < 0:
            row = int(np.flatnonzero((arr < 0).any(axis=1))[0])
            raise ValueError(f"faces hold a negative index (first at face {row})")
        f, k = arr.shape
        if k == 3:
            return np.array(arr, dtype=INDEX)
        return arr.reshape(-1)[fan_rows(np.full(f, k, dtype=INDEX))]

    flat, lengths = _flatten_faces(rows)
    if lengths.size == 0:
        return np.zeros((0, 3), dtype=INDEX)
    short = np.flatnonzero(lengths < 3)
    if short.size:
        i = int(short[0])
        raise ValueError(
            f"faces must have at least 3 indices each, but faces[{i}] has "
            f"{int(lengths[i])}"
        )
    if flat.size and flat.min() < 0:
        face = int(
            np.searchsorted(np.cumsum(lengths), np.argmax(flat < 0), side="right")
        )
        raise ValueError(f"faces hold a negative index (first at face {face})")
    return flat[fan_rows(lengths)]
