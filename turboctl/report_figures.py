"""The report's figure style: sizes and fonts legible when the page is printed.

A figure is drawn at 8 x 4.6 in and rendered at 100 dpi (800 px, most of the page's
1100 px text width; about 17 cm on A4), with 11 pt labels and legends of 9.5 pt: at print
size the smallest text stays above 7 pt. Thicker lines and a white legend frame keep
coinciding curves and their labels readable in black-and-white print.
"""

from __future__ import annotations

import contextlib

__all__ = ["FIGSIZE", "DPI", "PANEL_HEIGHT", "figure_style"]

#: inches of a one-panel figure; a stacked figure gets PANEL_HEIGHT per panel
FIGSIZE = (8.0, 4.6)
PANEL_HEIGHT = 1.9
DPI = 100

_STYLE = {
    "font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11,
    "xtick.labelsize": 10, "ytick.labelsize": 10, "legend.fontsize": 9.5,
    "legend.framealpha": 0.9, "lines.linewidth": 1.6, "axes.grid": False,
    "figure.titlesize": 13,
}


@contextlib.contextmanager
def figure_style():
    """Matplotlib's parameters for the report's figures, restored afterwards."""
    import matplotlib

    with matplotlib.rc_context(_STYLE):
        yield
