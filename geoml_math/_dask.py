"""The dask paths still gathered here, on :mod:`geoml_math._blockwise`.

The generic block map (:func:`map_points`, payload shipping, error
translation, :func:`is_dask_array`) lives in :mod:`geoml_math._blockwise`;
each module's dask path moves beside its NumPy path, and this module goes
when none is left here.
"""

from __future__ import annotations

import numpy as np

from geoml_math._blockwise import (
    PAYLOAD_PREFIX,
    check_coordinates,
    is_dask_array,
    map_points,
)
from geoml_math._numeric import FLOAT

__all__ = [
    "PAYLOAD_PREFIX",
    "is_dask_array",
    "map_points",
    "map_rbf",
]


# ----------------------------------------------------------------- HermiteRBF
_RBF_WHAT = ("value", "gradient", "evaluate")


def _rbf_block(payload, block):
    model, what, budget = payload
    if what == "value":
        return model(block, memory_budget=budget)
    value, gradient = model.evaluate(block, memory_budget=budget)
    if what == "gradient":
        return gradient
    return np.concatenate([value[:, None], gradient], axis=1)


def map_rbf(model, coordinates, what="value", *, memory_budget=None):
    """A fitted HermiteRBF evaluated over a dask array of locations.

    Parameters
    ----------
    model : HermiteRBF
        Fitted; pickled into the graph once (its weights and centres).
    coordinates : (n, d) dask.array.Array
        Locations in the caller's frame.
    what : {"value", "gradient", "evaluate"}
        ``model(x)``, ``model.gradient(x)`` or ``model.evaluate(x)``.
    memory_budget : int, optional
        Bytes per evaluation chunk inside a block; the model's by default.

    Returns
    -------
    (n,) dask array, (n, d) dask array, or a pair of them for "evaluate"
        Lazy float64; "evaluate" computes value and gradient in one pass
        per block.
    """
    from geoml_math._validation import check_choice
    from geoml_math.rbf import HermiteRBF

    if not isinstance(model, HermiteRBF):
        raise TypeError(f"model must be a HermiteRBF, got {type(model).__name__}")
    what = check_choice(what, "what", _RBF_WHAT)
    d = model._d
    query = check_coordinates(coordinates, "x", (d,))
    payload = (model, what, memory_budget)
    feature = "HermiteRBF on a dask array"
    if what == "value":
        return map_points(_rbf_block, query, payload, dtype=FLOAT, feature=feature)
    if what == "gradient":
        return map_points(
            _rbf_block, query, payload, dtype=FLOAT, columns=d, feature=feature
        )
    both = map_points(
        _rbf_block, query, payload, dtype=FLOAT, columns=d + 1, feature=feature
    )
    return both[:, 0], both[:, 1:]
