"""matplotlib for figures that are written, never shown: the one place that picks the backend."""
from __future__ import annotations


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend (figures are written, never shown)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt
