"""Figures of the multi-fidelity stage: test RMSE and NLPD against runs or simulation cost."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.ticker import NullLocator

from wheelgp.plots.common import plt

#: x axes of :func:`curve_figure`.
X_AXES = {
    "n_high_runs": "high-fidelity training runs",
    "simulation_seconds": "simulation cost of the training runs (CPU s)",
}
METRICS = (("rmse", "test RMSE"), ("nlpd", "test NLPD (nats)"))


def curve_figure(curve: pd.DataFrame, x: str, labels: dict[str, str]):
    """One row per dataset pair, columns RMSE and NLPD; one line per model with
    its by-run bootstrap 95 % interval as error bars.

    Parameters
    ----------
    curve : DataFrame
        the multi-fidelity table (``pair, model, n_high_runs, rmse, rmse_low,
        rmse_high, nlpd, nlpd_low, nlpd_high``) and, for ``x =
        "simulation_seconds"``, that column.
    x : one of :data:`X_AXES`
    labels : pair -> title of its row
    """
    if x not in X_AXES:
        raise ValueError(f"multifidelity figure: x must be one of {list(X_AXES)}")
    pairs = sorted(curve["pair"].unique()) if len(curve) else []
    nrows = max(len(pairs), 1)
    fig, axes = plt.subplots(nrows, 2, figsize=(10, 3.6 * nrows), squeeze=False)
    models = list(dict.fromkeys(curve["model"])) if len(curve) else []
    for row, pair in zip(axes, pairs, strict=False):
        data = curve[curve["pair"] == pair]
        for ax, (metric, label) in zip(row, METRICS, strict=True):
            for i, model in enumerate(models):
                part = data[data["model"] == model].sort_values(x)
                if part.empty:
                    continue
                xs = part[x].to_numpy(dtype=float)
                # a small multiplicative offset keeps the error bars apart
                xs = xs * (1.0 + 0.025 * (i - (len(models) - 1) / 2))
                ys = part[metric].to_numpy(dtype=float)
                err = np.vstack(
                    [ys - part[f"{metric}_low"].to_numpy(float), part[f"{metric}_high"] - ys]
                )
                ax.errorbar(xs, ys, yerr=np.clip(err, 0, None), marker="o", capsize=3, label=model)
            ax.set_xscale("log")
            if x == "n_high_runs":
                ticks = sorted(data[x].unique())
                ax.set_xticks(ticks, [str(int(t)) for t in ticks])
                ax.xaxis.set_minor_locator(NullLocator())
            ax.set_xlabel(X_AXES[x])
            ax.set_ylabel(label)
        row[0].set_title(labels.get(pair, pair), fontsize=10, loc="left")
        row[0].legend(fontsize=8)
    if not pairs:
        axes[0, 0].text(0.5, 0.5, "no multi-fidelity pair", ha="center", va="center")
    return fig
