"""Inside/outside by ray casting through Embree (embreex).

Embree works in single precision, so the caller centres the mesh and the
queries (on the mesh's bounding-box centre, in float64) before calling: at
mine-grid coordinates (6e6 m) float32 keeps only half a metre otherwise.

How a point is decided
----------------------
A ray from the point in a fixed direction crosses the surface an odd number of
times exactly when the point is inside a closed body, whichever way the body is
wound.  Embree reports only the nearest hit, so each ray is cast again from just
beyond its last hit until it leaves: one pass per crossing, over the rays still
going.  Embree's robust (watertight) mode is used, so a ray through an edge
hits one of the two triangles rather than slipping between them.

Parity is only trustworthy when every crossing is clean.  A ray that grazes an
edge or a vertex (a barycentric coordinate of the hit near 0), runs nearly
parallel to the face it hits, or meets a second crossing within the step used
to move past the first, is *suspect*: it may have counted a touch as a
crossing, or one crossing twice.  Suspect points, and only those, are cast
again in two more fixed directions; a clean direction decides, and the
majority of all three breaks the remaining ties (a point that is suspect in
every direction lies on the surface within rounding, where either answer is
right).  The three directions are fixed, unit and far from any axis or
diagonal, so lattice-aligned meshes and queries do not line up with them.
"""

from __future__ import annotations

import numpy as np

from geoml_math._lazy import require

__all__ = ["DIRECTIONS", "build_scene", "ray_parity", "inside_by_rays"]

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
    rtcore_scene = require("embreex.rtcore_scene", "inside_solid(method='embree')")
    construction = require("embreex.mesh_construction", "inside_solid(method='embree')")
    if points.shape[0] >= 2**31:
        raise ValueError(
            f"embree indexes vertices with int32; the mesh has {points.shape[0]}"
        )
    scene = rtcore_scene.EmbreeScene(robust=True)
    construction.TriangleMesh(
        scene,
        np.ascontiguousarray(points, dtype=np.float32),
        np.ascontiguousarray(triangles, dtype=np.int32),
    )
    return scene


def _step(points, triangles) -> float:
    """The step past a hit: a fixed fraction of the used vertices' extent."""
    used = np.zeros(points.shape[0], dtype=bool)
    used[triangles.reshape(-1)] = True
    half = float(np.abs(points[used]).max()) if used.any() else 0.0
    return max(half, float(np.finfo(np.float32).tiny)) * STEP_FRACTION


def ray_parity(scene, queries, direction, step):
    """Crossing parity of rays from each query along one direction.

    Parameters
    ----------
    scene : embreex.rtcore_scene.EmbreeScene
        The centred mesh.
    queries : (k, 3) ndarray of float64
        Centred ray origins.
    direction : (3,) ndarray of float64
        Unit ray direction.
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
    odd = np.zeros(k, dtype=bool)
    suspect = np.zeros(k, dtype=bool)
    travelled = np.zeros(k)
    d32 = np.asarray(direction, dtype=np.float32).reshape(1, 3)
    live = np.arange(k)
    while live.size:
        origins = queries[live] + travelled[live, None] * direction
        hits = scene.run(origins.astype(np.float32), d32, output=1)
        hit = hits["primID"] >= 0
        live = live[hit]
        if not live.size:
            break
        t = hits["tfar"][hit].astype(np.float64)
        u = hits["u"][hit]
        v = hits["v"][hit]
        ng = hits["Ng"][hit].astype(np.float64)
        bary = np.minimum(np.minimum(u, v), 1.0 - u - v)
        norm = np.linalg.norm(ng, axis=1)
        cosine = np.abs(ng @ direction)
        odd[live] ^= True
        suspect[live] |= (
            (bary < BARYCENTRIC_TOLERANCE)
            | (cosine <= GRAZING_COSINE * norm)
            | (t < step)
        )
        travelled[live] += t + step
    return odd, suspect


def inside_by_rays(points, triangles, queries, *, scene=None, step=None):
    """Whether each query is inside the closed surface, by ray parity.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Mesh vertices, already centred on the mesh's bounding-box centre.
    triangles : (m, 3) ndarray of int64
    queries : (k, 3) ndarray of float64
        Locations, centred on the same centre.
    scene : embreex.rtcore_scene.EmbreeScene, optional
        A scene built from the same points and triangles, to reuse across
        chunks of queries.
    step : float, optional
        The step past each hit (from :func:`build_scene`).

    Returns
    -------
    inside : (k,) ndarray of bool
    """
    if scene is None or step is None:
        scene, step = build_scene(points, triangles)
    odd, suspect = ray_parity(scene, queries, DIRECTIONS[0], step)
    redo = np.flatnonzero(suspect)
    if redo.size:
        q = queries[redo]
        a1, s1 = ray_parity(scene, q, DIRECTIONS[1], step)
        a2, s2 = ray_parity(scene, q, DIRECTIONS[2], step)
        majority = (odd[redo].astype(int) + a1 + a2) >= 2
        clean = (~s1).astype(int) + (~s2)
        clean_yes = (a1 & ~s1).astype(int) + (a2 & ~s2)
        decided = np.where(2 * clean_yes > clean, True, False)
        tie = (clean == 0) | (2 * clean_yes == clean)
        odd[redo] = np.where(tie, majority, decided)
    return odd


def build_scene(points, triangles):
    """Build the Embree scene and step once, for :func:`inside_by_rays` to reuse.

    Returns
    -------
    scene : embreex.rtcore_scene.EmbreeScene
    step : float
    """
    return _scene(points, triangles), _step(points, triangles)
