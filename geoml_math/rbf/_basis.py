"""The radial bases a HermiteRBF can be built on, and the check of a name."""

from __future__ import annotations

__all__ = ["BASES", "check_basis"]

#: ``r**3`` (Hermite, gradient constraints), ``r**2 log r`` and ``r``.
BASES = ("cubic", "thin_plate", "linear")


def check_basis(basis):
    """``basis`` if it names one of :data:`BASES`, else a ValueError listing them."""
    if not isinstance(basis, str) or basis not in BASES:
        listed = ", ".join(repr(b) for b in BASES)
        raise ValueError(f"basis must be one of {listed}, got {basis!r}")
    return basis
