"""Type aliases of the public signatures (annotations only: nothing runs here).

Shapes are not types: they are given in each docstring, as before.  What the
annotations say is the kind of thing a parameter takes and a function
returns, so an editor or a type checker can follow a script through the
library:

* :data:`ArrayLike` for any array input (a list, a tuple, an ndarray, a
  pandas column: whatever :func:`numpy.asarray` accepts);
* :data:`FloatArray`, :data:`IntArray`, :data:`BoolArray` for the float64,
  int64 and boolean arrays the library returns;
* :data:`PathArg` for a file name: ``str``, ``bytes`` or ``os.PathLike``;
* :data:`ProgressCallback` for a ``progress(stage, done, total)`` callable;
* :data:`MeshLike` for a whole surface given as one argument: a
  ``trimesh.Trimesh``, a ``pyvista.PolyData``, a
  :class:`~geoml_math.adapters.DxfMesh`-like result of :func:`read_dxf` or a
  ``(points, triangles)`` pair.  Described by protocols, so neither trimesh
  nor pyvista is imported to check a script's types.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, Protocol, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ArrayLike",
    "FloatArray",
    "IntArray",
    "BoolArray",
    "PathArg",
    "ProgressCallback",
    "TrimeshLike",
    "PolyDataLike",
    "ReadMeshLike",
    "MeshLike",
]

FloatArray: TypeAlias = NDArray[np.float64]
IntArray: TypeAlias = NDArray[np.int64]
BoolArray: TypeAlias = NDArray[np.bool_]
PathArg: TypeAlias = str | bytes | os.PathLike[str] | os.PathLike[bytes]
#: ``progress(stage, done, total)``, as the readers and ``validate`` call it.
ProgressCallback: TypeAlias = Callable[[str, int, int], object]


class TrimeshLike(Protocol):
    """What is used of a ``trimesh.Trimesh``: its vertices and faces."""

    @property
    def vertices(self) -> Any: ...

    @property
    def faces(self) -> Any: ...


class PolyDataLike(Protocol):
    """What is used of a ``pyvista.PolyData``: its points and cells."""

    @property
    def points(self) -> Any: ...

    @property
    def faces(self) -> Any: ...


class ReadMeshLike(Protocol):
    """What is used of a mesh a reader returned (``read_dxf``'s ``DxfMesh``)."""

    @property
    def points(self) -> Any: ...

    @property
    def triangles(self) -> Any: ...


MeshLike: TypeAlias = (
    TrimeshLike | PolyDataLike | ReadMeshLike | tuple[ArrayLike, ArrayLike]
)
