"""Figures (matplotlib, drawn off-screen): a plan's routes and timeline, the Pareto fronts and
the paper's SAGA-vs-RA table."""

from .pareto import pareto_figure
from .plan import plot_plan, routes_figure, timeline_bars, timeline_figure
from .table2 import table2_figure

__all__ = ["pareto_figure", "plot_plan", "routes_figure", "table2_figure", "timeline_bars", "timeline_figure"]
