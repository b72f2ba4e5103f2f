"""Inside/outside by ray casting through Embree (embreex).

Embree works in single precision, so the caller centres the mesh and the
queries (on the mesh's bounding-box centre, in float64) before calling: at
mine-grid coordinates (6e6 m) float32 keeps only half a metre otherwise.

How a point is decided: a ray from the point crosses the surface an odd number
of times exactly when the point is inside a closed body, whichever way the
body is wound. Each point casts along whichever of six fixed directions
(``DIRECTIONS`` and their negatives) leaves the mesh's bounding box soonest,
crossing fewest triangles. Embree reports only the nearest hit, so each ray is
cast again from just beyond its last hit until it leaves: one pass per
crossing, over the rays still going. Embree's robust (watertight) mode is
used, so a ray through an edge hits one of the two triangles rather than
slipping between them.

embreex is optional: its wheels (4.4) are for Linux and Windows on x86-64
and for macOS (on Apple silicon from macOS 13), and there is no sdist, so it
does not install on Linux on ARM (a Docker image on an Apple silicon Mac, a
Raspberry Pi, AWS Graviton), on Alpine (musl) or on older macOS on arm64.
:func:`available` says whether it imports, so that ``inside_solid``'s default
engine can fall back to libigl's winding number, and :func:`require_embree`
turns an explicit request without it into an ImportError naming the
``embree`` extra.

Parity is only trustworthy when every crossing is clean. A ray that grazes an
edge or a vertex (a barycentric coordinate of the hit near 0), runs nearly
parallel to the face it hits, or meets a second crossing within the step used
to move past the first, is *suspect*: it may have counted a touch as a
crossing, or one crossing twice. Suspect points, and only those, are cast
again along the other two axes of ``DIRECTIONS``; a clean direction decides,
and the majority of all three breaks the remaining ties (a point that is
suspect in every direction lies on the surface within rounding, where either
answer is right). The three directions are fixed, unit and far from any axis
or diagonal, so lattice-aligned meshes and queries do not line up with them.
"""

from __future__ import annotations

import importlib
from typing import Any, NamedTuple

import numpy as np

from geoml_math._lazy import foreign_errors, require

__all__ = [
    "EXTRA",
    "available",
    "require_embree",
    "DIRECTIONS",
    "Scene",
    "build_scene",
    "first_directions",
    "ray_parity",
    "inside_by_rays",
]

#: The geoml-math extra that installs embreex.
EXTRA = "embree"

_MODULES = ("embreex.rtcore_scene", "embreex.mesh_construction")


def available() -> bool:
    """Whether embreex imports here (it has no wheel for Linux on ARM, say).

    Not cached: an import already done is a dictionary look-up, and a test
    that hides embreex (``sys.modules["embreex"] = None``) is seen at once.
    """
    try:
        for module in _MODULES:
            importlib.import_module(module)
    except ImportError:
        return False
    return True


def require_embree(feature: str) -> None:
    """Raise ImportError naming the ``embree`` extra unless embreex imports.

    Parameters
    ----------
    feature : str
        What needs it, e.g. ``"inside_solid(method='embree')"``.
    """
    try:
        for module in _MODULES:
            require(module, feature, EXTRA)
    except ImportError as exc:
        raise ImportError(
            f"{exc}. embreex has wheels only for Linux and Windows on x86-64 "
            "and for macOS 13+; elsewhere "
            "leave method at 'auto' (libigl's winding number), without "
            "cross_check"
        ) from exc.__cause__


_D = np.array(
    [
        [0.5376639, 0.8318249, 0.1378061],
        [-0.7212469, 0.2961533, 0.6262131],
        [0.2318101, -0.5411663, 0.8083207],
    ]
)
#: The three fixed ray directions (unit rows, none near an axis or diagonal).
DIRECTIONS = _D / np.linalg.norm(_D, axis=1, keepdims=True)

#: A hit this close (in barycentric terms) to an edge makes its ray suspect.
BARYCENTRIC_TOLERANCE = 1e-3
#: A hit with |cos| between ray and face normal below this makes it suspect.
GRAZING_COSINE = 1e-3
#: Step past each hit, as a fraction of the mesh's half extent (64 float32 ulps).
STEP_FRACTION = 2.0**-17


def _scene(points, triangles):
    """An Embree scene of the (already centred) triangles."""
    feature = "inside_solid(method='embree')"
    require_embree(feature)
    rtcore_scene = require("embreex.rtcore_scene", feature, EXTRA)
    construction = require("embreex.mesh_construction", feature, EXTRA)
    if points.shape[0] >= 2**31:
        raise ValueError(
            f"embree indexes vertices with int32; the mesh has {points.shape[0]}"
        )
    with foreign_errors("embree's scene build"):
        scene = rtcore_scene.EmbreeScene(robust=True)
        construction.TriangleMesh(
            scene,
            np.ascontiguousarray(points, dtype=np.float32),
            np.ascontiguousarray(triangles, dtype=np.int32),
        )
    return scene


def ray_parity(
    scene: Any, queries: np.ndarray, directions: np.ndarray, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Crossing parity of rays from each query.

    Parameters
    ----------
    scene : embreex.rtcore_scene.EmbreeScene
        The centred mesh.
    queries : (k, 3) ndarray of float64
        Centred ray origins.
    directions : (3,) or (k, 3) ndarray of float64
        Unit ray direction, one for all or one per query.
    step : float
        How far past each hit the next cast starts.

    Returns
    -------
    odd : (k,) ndarray of bool
        Whether the ray crossed the surface an odd number of times.
    suspect : (k,) ndarray of bool
        Whether some hit was near an edge, grazing, or closer than ``step`` to
        the one before, so that ``odd`` may be wrong.
    """
    k = queries.shape[0]
    directions = np.broadcast_to(np.asarray(directions, dtype=np.float64), (k, 3))
    odd = np.zeros(k, dtype=bool)
    suspect = np.zeros(k, dtype=bool)
    travelled = np.zeros(k)
    live = np.arange(k)
    while live.size:
        d = directions[live]
        origins = queries[live] + travelled[live, None] * d
        with foreign_errors("embree's ray cast"):
            hits = scene.run(origins.astype(np.float32), d.astype(np.float32), output=1)
        hit = hits["primID"] >= 0
        live = live[hit]
        if not live.size:
            break
        t = hits["tfar"][hit].astype(np.float64)
        u = hits["u"][hit]
        v = hits["v"][hit]
        ng = hits["Ng"][hit].astype(np.float64)
        bary = np.minimum(np.minimum(u, v), 1.0 - u - v)
        norm = np.sqrt(np.einsum("ij,ij->i", ng, ng))
        cosine = np.abs(np.einsum("ij,ij->i", ng, d[hit]))
        odd[live] ^= True
        suspect[live] |= (
            (bary < BARYCENTRIC_TOLERANCE)
            | (cosine <= GRAZING_COSINE * norm)
            | (t < step)
        )
        travelled[live] += t + step
    return odd, suspect


def _exit_distances(queries, lo, hi):
    """Distance to leave the box ``[lo, hi]`` along each of ``+/-DIRECTIONS``.

    Returns
    -------
    (k, 6) ndarray of float64
        Columns for ``DIRECTIONS[0..2]`` and then their negatives.
    """
    up = [hi[j] - queries[:, j] for j in range(3)]  # >= 0 inside the box
    down = [lo[j] - queries[:, j] for j in range(3)]  # <= 0 inside the box
    out = np.empty((queries.shape[0], 6))
    for a, d in enumerate(DIRECTIONS):
        for col, sense in ((a, 1.0), (a + 3, -1.0)):
            t = None
            for j in range(3):  # no entry of DIRECTIONS is zero
                dj = sense * d[j]
                tj = (up[j] if dj > 0 else down[j]) / dj
                t = tj if t is None else np.minimum(t, tj, out=t)
            out[:, col] = t
    return out


def inside_by_rays(
    points: np.ndarray,
    triangles: np.ndarray,
    queries: np.ndarray,
    *,
    scene: Scene | None = None,
) -> np.ndarray:
    """Whether each query is inside the closed surface, by ray parity.

    Each query casts first along whichever of the six fixed directions
    (``DIRECTIONS`` and their negatives) leaves the mesh's bounding box
    soonest, which crosses the fewest triangles on average; suspect rays are
    cast again along the other two axes of ``DIRECTIONS``, each in its shorter
    sense.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Mesh vertices, already centred on the mesh's bounding-box centre.
    triangles : (m, 3) ndarray of int64
    queries : (k, 3) ndarray of float64
        Locations, centred on the same centre.
    scene : Scene, optional
        From :func:`build_scene` on the same points and triangles, to reuse
        across chunks of queries.

    Returns
    -------
    inside : (k,) ndarray of bool
    """
    if scene is None:
        scene = build_scene(points, triangles)
    first, sign = _first_rays(queries, scene.lo, scene.hi)
    odd, suspect = ray_parity(
        scene.embree, queries, _signed_rows(first, sign, None), scene.step
    )
    redo = np.flatnonzero(suspect)
    if redo.size:
        q = queries[redo]
        votes = []
        for turn in (1, 2):
            axis = (first[redo] + turn) % 3
            votes.append(
                ray_parity(
                    scene.embree, q, _signed_rows(axis, sign[redo], None), scene.step
                )
            )
        (a1, s1), (a2, s2) = votes
        majority = (odd[redo].astype(int) + a1 + a2) >= 2
        clean = (~s1).astype(int) + (~s2)
        clean_yes = (a1 & ~s1).astype(int) + (a2 & ~s2)
        decided = 2 * clean_yes > clean
        tie = (clean == 0) | (2 * clean_yes == clean)
        odd[redo] = np.where(tie, majority, decided)
    return odd


def _first_rays(queries, lo, hi):
    """Per query, the axis of ``DIRECTIONS`` cast first and the sense of each.

    Returns
    -------
    first : (k,) ndarray of int
        The axis whose shorter sense leaves the box ``[lo, hi]`` soonest.
    sign : (k, 3) ndarray of float64
        +1 or -1 per axis: the shorter sense.
    """
    exits = _exit_distances(queries, lo, hi)
    forward = exits[:, :3] <= exits[:, 3:]
    shortest = np.where(forward, exits[:, :3], exits[:, 3:])
    return np.argmin(shortest, axis=1), np.where(forward, 1.0, -1.0)


def first_directions(queries: np.ndarray, scene: Scene) -> np.ndarray:
    """The direction each query's first ray is cast in, (k, 3).

    Parameters
    ----------
    queries : (k, 3) ndarray of float64
        Centred locations.
    scene : Scene
        From :func:`build_scene`.

    Returns
    -------
    directions : (k, 3) ndarray of float64
        One of the rows of ``DIRECTIONS`` or its negative.
    """
    first, sign = _first_rays(queries, scene.lo, scene.hi)
    return _signed_rows(first, sign, None)


def _signed_rows(axis, sign, rows):
    """Per-row direction ``sign[row, axis] * DIRECTIONS[axis]``."""
    rows = np.arange(axis.shape[0]) if rows is None else rows
    return DIRECTIONS[axis] * sign[rows, axis][:, None]


class Scene(NamedTuple):
    """An Embree scene with what ray casting needs to know about the mesh."""

    embree: object
    step: float
    lo: np.ndarray
    hi: np.ndarray


def build_scene(points: np.ndarray, triangles: np.ndarray) -> Scene:
    """Build the Embree scene once, for :func:`inside_by_rays` to reuse.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Centred mesh vertices.
    triangles : (m, 3) ndarray of int64

    Returns
    -------
    scene : Scene
        The embreex scene (``embree``), the step past each hit (``step``)
        and the bounding box of the used vertices (``lo``, ``hi``).
    """
    used = np.zeros(points.shape[0], dtype=bool)
    used[triangles.reshape(-1)] = True
    lo, hi = points[used].min(axis=0), points[used].max(axis=0)
    half = max(float(np.abs(lo).max()), float(np.abs(hi).max()))
    step = max(half, float(np.finfo(np.float32).tiny)) * STEP_FRACTION
    return Scene(_scene(points, triangles), step, lo, hi)
