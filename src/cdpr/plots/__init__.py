"""Figures (matplotlib is imported only here, when a figure is made): of results
(``results``), of sweeps (``sweep``), of workspaces (``workspace``); ``style`` holds the
common look and the atomic saving. The paper reproduction's figures are
``cdpr.reproduce.figures``."""

from .results import plot_cable_shapes, plot_comparison, plot_result

__all__ = ["plot_cable_shapes", "plot_comparison", "plot_result"]
