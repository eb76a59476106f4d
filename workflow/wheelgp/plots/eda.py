"""Exploratory figures of the thesis's section 3.4 (Figs 3.1-3.11)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from wheelgp.contract import AXES, HEIGHT_MAP_EXTENT_M, HEIGHT_MAP_SIDE, KINEMATIC_GROUPS
from wheelgp.plots.common import plt


def sample_rows(frame: pd.DataFrame, n: int, seed: int) -> pd.DataFrame:
    """At most ``n`` rows of ``frame``, drawn with ``seed``, in their original order."""
    if len(frame) <= n:
        return frame
    return frame.sample(n=n, random_state=seed).sort_index()


def gaussian_kde_1d(values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Gaussian kernel density of ``values`` at ``grid``, bandwidth by Scott's rule.

    The density of ``scipy.stats.gaussian_kde(values)(grid)`` for one dimension (standard
    deviation ``std(values, ddof=1) * n ** (-1/5)``), without importing scipy.stats, which
    costs a second or two per job for these figures alone.
    """
    values = np.asarray(values, dtype=float)
    n = values.size
    bandwidth = np.sqrt(np.cov(values, ddof=1)) * n ** (-1.0 / 5.0)
    density = np.empty(len(grid))
    for start in range(0, len(grid), 32):  # 32 grid points at a time: memory O(32 n)
        z = (grid[start : start + 32, None] - values[None, :]) / bandwidth
        density[start : start + 32] = np.exp(-0.5 * z * z).sum(axis=1)
    return density / (n * bandwidth * np.sqrt(2.0 * np.pi))


def _kde_line(ax, values: np.ndarray, label: str) -> None:
    values = values[np.isfinite(values)]
    if values.size < 2 or np.ptp(values) == 0:
        ax.axvline(values[0] if values.size else 0.0, label=f"{label} (constant)", ls=":")
        return
    grid = np.linspace(values.min(), values.max(), 256)
    ax.plot(grid, gaussian_kde_1d(values, grid), label=label)


def density_figure(table: pd.DataFrame, columns: list[str], title: str, sample: int, seed: int):
    """Kernel density of each column, one panel per quantity (Figs 3.2 / 3.7).

    Columns of one physical quantity (force_x/y/z, ...) share a panel, as in
    the thesis; columns outside the wheel contract get a panel each.
    """
    data = sample_rows(table, sample, seed)
    groups: dict[str, list[str]] = {}
    for column in columns:
        family = next((g for g in KINEMATIC_GROUPS if column in {f"{g}_{a}" for a in AXES}), column)
        groups.setdefault(family, []).append(column)
    n = len(groups)
    ncols = min(3, n)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols, 3.2 * nrows), squeeze=False)
    for ax, (family, members) in zip(axes.flat, groups.items(), strict=False):
        for column in members:
            _kde_line(ax, data[column].to_numpy(float), column)
        ax.set_title(family)
        ax.set_ylabel("density")
        ax.legend(fontsize=8)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(title)
    return fig


def correlation_figure(corr: pd.DataFrame, title: str):
    """Heatmap of a correlation matrix (Figs 3.3 / 3.8); ``corr`` has a ``column`` column."""
    matrix = corr.set_index("column")
    fig, ax = plt.subplots(figsize=(1.0 + 0.55 * len(matrix), 0.6 + 0.5 * len(matrix)))
    image = ax.imshow(matrix.to_numpy(float), vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(len(matrix)), matrix.columns, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(len(matrix)), matrix.index, fontsize=8)
    ax.grid(False)
    if len(matrix) <= 20:
        for (i, j), value in np.ndenumerate(matrix.to_numpy(float)):
            if np.isfinite(value):
                ax.text(j, i, f"{value:.2f}", ha="center", va="center", fontsize=6)
    fig.colorbar(image, ax=ax, shrink=0.8, label="Pearson r")
    ax.set_title(title)
    return fig


def target_density_figure(splits: dict[str, pd.Series], target: str, title: str):
    """Target density per split (Figs 3.4 / 3.9): the test set is never shown here."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for name, values in splits.items():
        _kde_line(ax, values.to_numpy(float), f"{name} (n={len(values)})")
    ax.set_xlabel(target)
    ax.set_ylabel("density")
    ax.legend()
    ax.set_title(title)
    return fig


def tsne_embedding(
    X: np.ndarray, dims: int, perplexity: float, max_iter: int, seed: int
) -> np.ndarray:
    """Seeded t-SNE of standardised ``X`` (thesis: perplexity 40, 1000 iterations)."""
    from sklearn.manifold import TSNE

    X = (X - X.mean(axis=0)) / np.where(X.std(axis=0) > 0, X.std(axis=0), 1.0)
    perplexity = min(perplexity, max(2.0, (len(X) - 1) / 3))
    return TSNE(
        n_components=dims,
        perplexity=perplexity,
        max_iter=max_iter,
        init="pca",
        random_state=seed,
    ).fit_transform(X)


def tsne_figure(embedding: np.ndarray, colour: np.ndarray, target: str, title: str):
    """t-SNE scatter coloured by the target (Figs 3.5 / 3.10), 2-D or 3-D."""
    dims = embedding.shape[1]
    fig = plt.figure(figsize=(6, 5))
    if dims == 3:
        ax = fig.add_subplot(projection="3d")
        points = ax.scatter(*embedding.T, c=colour, s=4, cmap="viridis")
    else:
        ax = fig.add_subplot()
        points = ax.scatter(*embedding.T, c=colour, s=4, cmap="viridis")
    fig.colorbar(points, ax=ax, shrink=0.7, label=target)
    ax.set_title(title)
    return fig


def scree_figure(explained: pd.DataFrame, threshold: float, title: str):
    """Explained variance per component on a log axis (Figs 3.6 / 3.11)."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    index = np.arange(1, len(explained) + 1)
    ax.semilogy(index, explained["explained_variance_ratio"], "o-", label="per component")
    ax.semilogy(index, explained["cumulative_ratio"], "s--", label="cumulative")
    ax.axhline(threshold, color="grey", ls=":", label=f"threshold {threshold:.0%}")
    kept = int(explained["kept"].sum())
    ax.axvline(kept, color="tab:red", ls=":", label=f"{kept} components kept")
    ax.set_xticks(index)
    ax.set_xlabel("principal component")
    ax.set_ylabel("explained variance ratio")
    ax.legend(fontsize=8)
    ax.set_title(title)
    return fig


def height_map_figure(height_map: np.ndarray, run_id: str, step: int, title: str):
    """One 64 x 64 height map in millimetres (Fig 3.1); row index = x, as in the contract."""
    side = HEIGHT_MAP_EXTENT_M * 100 / 2
    image = np.asarray(height_map, float).reshape(HEIGHT_MAP_SIDE, HEIGHT_MAP_SIDE) * 1000
    fig, ax = plt.subplots(figsize=(5, 4.2))
    shown = ax.imshow(image.T, origin="lower", extent=(-side, side, -side, side), cmap="terrain")
    ax.grid(False)
    ax.set_xlabel("x [cm] (direction of travel)")
    ax.set_ylabel("y [cm]")
    fig.colorbar(shown, ax=ax, label="height [mm]")
    ax.set_title(f"{title}\n{run_id}, step {step}")
    return fig
