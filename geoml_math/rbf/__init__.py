"""Parameter-free Hermite RBF implicit surfaces (placeholder: being built)."""

__all__ = ["solve_hermite", "field", "HermiteRBF"]
