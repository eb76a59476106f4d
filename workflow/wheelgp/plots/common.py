"""Figure output shared by every plot: PNG + SVG, deterministic, atomic."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from wheelgp.io import atomic_path  # noqa: E402

# A fixed hash salt and no date make SVG output identical across reruns.
plt.rcParams["svg.hashsalt"] = "wheelgp"
plt.rcParams["figure.dpi"] = 100
plt.rcParams["savefig.dpi"] = 120
plt.rcParams["axes.grid"] = True
plt.rcParams["grid.alpha"] = 0.3


def save_figure(fig, png: str | os.PathLike, svg: str | os.PathLike | None = None) -> None:
    """Write ``fig`` to ``png`` (and ``svg``) atomically and close it."""
    fig.tight_layout()
    with atomic_path(png) as tmp:
        fig.savefig(tmp, format="png", metadata={"Software": None})
    if svg is not None:
        with atomic_path(svg) as tmp:
            fig.savefig(tmp, format="svg", metadata={"Date": None})
    plt.close(fig)
