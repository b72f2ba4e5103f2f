"""Is a triangle mesh a closed, oriented 2-manifold?  Asking manifold3d.

The triangles are read as indexed: nothing is merged here.  Welding is the
caller's business (``inside_solid(check=True)`` welds as ``open_edges`` does
before asking), because manifold3d's own ``Mesh.merge`` joins only vertices
within its tiny bounding-box tolerance and so would call open a body that the
library's edge counts call closed.  Nothing is changed in the caller's arrays.
"""

from __future__ import annotations

import numpy as np

from geoml_math._lazy import foreign_errors, require

__all__ = ["manifold_status"]


def manifold_status(points: np.ndarray, triangles: np.ndarray) -> tuple[bool, str]:
    """Whether the triangles bound a closed manifold, and manifold3d's reason.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
    triangles : (m, 3) ndarray of int64
        Already welded: corners at one place must share one index.

    Returns
    -------
    closed : bool
        True when manifold3d accepts the mesh as an oriented closed manifold
        (either orientation: a body wound inward passes too).
    status : str
        manifold3d's status name, e.g. ``"NoError"`` or ``"NotManifold"``.
    """
    manifold3d = require("manifold3d", "inside_solid(check=True)")
    if triangles.shape[0] == 0:
        return False, "NoTriangles"
    centre = (points.min(axis=0) + points.max(axis=0)) / 2.0
    with foreign_errors("manifold3d"):
        mesh = manifold3d.Mesh64(
            np.ascontiguousarray(points - centre, dtype=np.float64),
            np.ascontiguousarray(triangles, dtype=np.uint64),
        )
        return _status_of(manifold3d, mesh)


def _status_of(manifold3d, mesh):
    """manifold3d's verdict on ``mesh`` as ``(ok, name)``, on 3.x and 4.x alike.

    manifold3d 3.x builds a Manifold from any mesh and reports the problem in
    ``status()``; 4.0 raises ``manifold3d.ManifoldError`` with the same
    ``Error`` member in its ``code``.  Both are turned into the status name,
    so no manifold3d exception type leaves this module.
    """
    error_type = getattr(manifold3d, "ManifoldError", None)
    try:
        status = manifold3d.Manifold(mesh).status()
    except Exception as exc:
        if error_type is None or not isinstance(exc, error_type):
            raise
        status = getattr(exc, "code", None)
        if status is None:  # a 4.x error without its code: keep its words
            return False, _camel(str(exc)) or "ManifoldError"
    name = getattr(status, "name", str(status).rsplit(".", 1)[-1])
    return name == "NoError", name


def _camel(text):
    """``"Not manifold"`` -> ``"NotManifold"``, as the status enum spells it."""
    return "".join(word[:1].upper() + word[1:] for word in text.split())
