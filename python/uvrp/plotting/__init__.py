"""Figures (matplotlib, drawn off-screen): Pareto fronts, and more as the product grows."""

from .pareto import pareto_figure

__all__ = ["pareto_figure"]
