"""TensorFlow helpers (placeholder: being built)."""

__all__ = [
    "silence_retracing_notices",
    "pairwise_dist",
    "training_step",
    "ensure_rank_2",
    "batched_dataset",
]
