"""Placeholder: being built (see the issue tracker)."""

__all__ = ["declustering_weights"]


def declustering_weights(coordinates, values=None, cell=None, origins=4, n_sizes=24):
    raise NotImplementedError("declustering_weights is not built yet")
