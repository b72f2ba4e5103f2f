"""The zero level set of a field over a grid too large to hold: block by block.

The grid's cells are cut into blocks that share their boundary nodes (an
overlap of one node).  Each block's node values are evaluated, marching
cubes runs on the block alone, and the pieces are joined.  A vertex on a
face two blocks share lies on an edge of that face, so both blocks compute
it from the same two node values; and every block's vertices are put in
global grid-index coordinates (block offset plus marching cubes' local
index) before being scaled, so the two copies are the same float64 numbers
and merge exactly: no seam, no welding tolerance.  The joined mesh then goes
through the finishing the one-piece contour has
(:func:`geoml_math.rbf._contour.finish_contour`).
"""

from __future__ import annotations

import itertools
import numbers
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geoml_math._grid import mean_step
from geoml_math.rbf._contour import (
    MAX_CONTOUR_NODES,
    Contour,
    check_node_budget,
    empty_contour,
    finish_contour,
    grid_axes,
    weld_exact,
)

__all__ = ["chunked_contour", "DEFAULT_BLOCK_CELLS", "MAX_BLOCKS"]

#: Cells per block side by default (129**3 nodes, 17 MB of values a block).
DEFAULT_BLOCK_CELLS = 128

#: The most blocks a chunked contour is cut into: each is one evaluation
#: call and one marching cubes run, whose fixed cost (about a millisecond)
#: a tiny chunk on a large grid would multiply without bound.
MAX_BLOCKS = 2**16


def _chunks(chunk):
    if isinstance(chunk, numbers.Integral):
        sizes = (chunk,) * 3
    elif isinstance(chunk, (tuple, list)):
        sizes = tuple(chunk)
    else:
        sizes = ()
    if len(sizes) != 3 or not all(
        isinstance(c, numbers.Integral) and not isinstance(c, bool) for c in sizes
    ):
        raise TypeError(f"chunk must be an int or three ints, got {chunk!r}")
    if min(sizes) < 1:
        raise ValueError(f"chunk must be at least 1 cell per axis, got {chunk!r}")
    return tuple(int(c) for c in sizes)


def _starts(n_nodes, cells):
    """First node of each block along an axis; blocks share their end node."""
    return list(range(0, max(n_nodes - 1, 1), cells))


def chunked_contour(
    evaluate: Callable[[NDArray[np.float64]], ArrayLike],
    grid: Any,
    *,
    chunk: int | tuple[int, int, int] = DEFAULT_BLOCK_CELLS,
    gradient: Callable[[NDArray[np.float64]], ArrayLike] | None = None,
    name: str = "implicit",
    max_nodes: int = MAX_CONTOUR_NODES,
) -> Contour:
    """The zero level set of a field over a 3-D grid, evaluated block by block.

    The same surface as :meth:`HermiteRBF.contour` gives in one piece (up
    to vertex and triangle order), with the memory of one block of node
    values rather than of the whole grid.

    Parameters
    ----------
    evaluate : callable or HermiteRBF
        ``evaluate(x) -> (q,)`` field values at ``(q, 3)`` locations, e.g. a
        fitted :class:`HermiteRBF`.
    grid : sequence of 3 1-D array_like, or an object with ``.grid``
        Evenly spaced axes; the field is evaluated at their nodes.
    chunk : int or (3,) ints
        Cells per block side; a block holds ``(chunk + 1)**3`` nodes.
    gradient : callable, optional
        ``gradient(x) -> (q, 3)``, for the winding and the normals;
        ``evaluate.gradient`` when it has one, else central differences of
        ``evaluate`` at a hundredth of the grid step.
    name : str
        The variable's name, carried on the result.
    max_nodes : int
        The work budget: a grid of more nodes is refused (2**27 by default,
        ``MAX_CONTOUR_NODES``), as is a chunk that cuts it into more than
        ``MAX_BLOCKS`` (65536) blocks.

    Returns
    -------
    Contour
        ``(points, triangles, normals, closed, name)`` as
        :meth:`HermiteRBF.contour` returns: marching cubes at zero
        (scikit-image), wound so that normals point toward increasing field,
        then :func:`~geoml_math.geometry.drop_degenerate_faces` and
        :func:`~geoml_math.geometry.split_touching_edges`.

    Notes
    -----
    Blocks overlap by one node, so every cell of the grid is in exactly one
    block and marching cubes sees each cell's eight corner values, as it
    does in one piece.  scikit-image's marching cubes (Lewiner) settles an
    ambiguous face from that face's four values alone, so two blocks
    sharing a face cut it alike.  A block whose values do not reach zero is
    skipped once evaluated.  Vertices shared by two blocks are merged when
    they are bitwise equal, which they are by construction (see the module
    notes); nothing else is merged before the clean-up.
    """
    if not callable(evaluate):
        raise TypeError(f"evaluate must be callable, got {type(evaluate).__name__}")
    if not isinstance(name, str):
        raise TypeError(f"name must be a string, got {type(name).__name__}")
    ax = grid_axes(grid)
    check_node_budget(ax, max_nodes)
    cells = _chunks(chunk)
    blocks = 1
    for a, c in zip(ax, cells):
        blocks *= len(_starts(a.size, c))
    if blocks > MAX_BLOCKS:
        raise ValueError(
            f"chunk={chunk!r} cuts the grid into {blocks:,} blocks, more than "
            f"{MAX_BLOCKS:,}: use a larger chunk (the default, "
            f"{DEFAULT_BLOCK_CELLS}, holds 17 MB of values a block)"
        )
    if gradient is None:
        gradient = getattr(evaluate, "gradient", None)
    if gradient is None:
        gradient = _central_differences(evaluate, ax)
    elif not callable(gradient):
        raise TypeError(f"gradient must be callable, got {type(gradient).__name__}")
    from geoml_math.adapters._marching import marching_cubes

    shape = tuple(a.size for a in ax)
    steps = np.array([float(mean_step(a)) for a in ax])
    origin = np.array([a[0] for a in ax])
    lo, hi = np.inf, -np.inf
    verts, faces, count = [], [], 0
    starts = [_starts(n, c) for n, c in zip(shape, cells)]
    for corner in itertools.product(*starts):
        stop = [min(s + c, n - 1) for s, c, n in zip(corner, cells, shape)]
        sub = [a[s : e + 1] for a, s, e in zip(ax, corner, stop)]
        mesh = np.meshgrid(*sub, indexing="ij")
        nodes = np.stack([m.reshape(-1) for m in mesh], axis=1)
        vol = np.asarray(evaluate(nodes), dtype=np.float64).reshape(mesh[0].shape)
        vmin, vmax = float(vol.min()), float(vol.max())
        lo, hi = min(lo, vmin), max(hi, vmax)
        if not (vmin <= 0.0 <= vmax) or vmin == vmax:
            continue
        try:
            v, f = marching_cubes(vol, feature="chunked_contour")
        except RuntimeError:  # "No surface found": zero only at corners
            continue
        # global grid-index coordinates: exact on shared faces
        verts.append(v + np.asarray(corner, dtype=np.float64))
        faces.append(f + count)
        count += len(v)
    if not (lo < 0.0 < hi) or not faces:
        return empty_contour(name)
    unique, tri = weld_exact(np.concatenate(verts), np.concatenate(faces))
    return finish_contour(unique * steps + origin, tri, gradient, name)


def _central_differences(evaluate, ax):
    h = np.array([0.01 * (a[-1] - a[0]) / (a.size - 1) for a in ax])

    def gradient(x):
        x = np.asarray(x, dtype=np.float64)
        out = np.empty_like(x)
        for i in range(3):
            dx = np.zeros(3)
            dx[i] = h[i]
            out[:, i] = (
                np.asarray(evaluate(x + dx)) - np.asarray(evaluate(x - dx))
            ) / (2.0 * h[i])
        return out

    return gradient
