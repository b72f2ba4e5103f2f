"""TensorFlow helpers in everyday use.

Importing this module installs :func:`silence_retracing_notices`, so
TensorFlow's retracing notices about geoml-math's own graphs are dropped
until it is called with False.
"""

from geoml_math._lazy import require

# Without the extra, the import fails naming it, not with a bare
# "No module named 'tensorflow'".
require("tensorflow", "geoml_math.tf", "tf")
del require  # not a public name of this module

from geoml_math.tf._helpers import (  # noqa: E402 (after the guard)
    batched_dataset,
    ensure_rank_2,
    pairwise_dist,
    silence_retracing_notices,
    training_step,
)

__all__ = [
    "silence_retracing_notices",
    "pairwise_dist",
    "training_step",
    "ensure_rank_2",
    "batched_dataset",
]

silence_retracing_notices(True)
