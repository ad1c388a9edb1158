"""Figures (matplotlib, drawn off-screen): a plan's routes and timeline, the Pareto fronts and
the paper's SAGA-vs-RA table. Each `*_image` function renders to bytes; `plot_plan` and the
experiments' `write` render every figure before writing any file."""

from .pareto import pareto_figure, pareto_image
from .plan import plan_images, plot_plan, routes_figure, routes_image, timeline_bars, timeline_figure, timeline_image
from .table2 import table2_figure, table2_image

__all__ = ["pareto_figure", "pareto_image", "plan_images", "plot_plan", "routes_figure", "routes_image",
           "table2_figure", "table2_image", "timeline_bars", "timeline_figure", "timeline_image"]
