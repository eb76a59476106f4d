"""The multi-fidelity table as Markdown, with the goal read from the intervals."""

from __future__ import annotations

import pandas as pd

from wheelgp.io import markdown_table

#: Multi-fidelity models (the candidates for the goal) and the tree peers.
MULTIFIDELITY_MODELS = ("ar1", "nargp")
TREE_PEERS = ("hgb", "hgb_with_low")


def _interval(value, low, high) -> str:
    return f"{value:.3g} [{low:.3g}, {high:.3g}]"


def goal_verdict(
    table: pd.DataFrame, reference: str, max_high_runs: int = 20, ratio: float = 0.8
) -> list[str]:
    """One line per size <= ``max_high_runs``: does the best multi-fidelity GP reach
    ``ratio`` x the reference RMSE with the difference interval below zero, and is it
    no worse than the tree peers (their RMSE difference interval not below its own)?"""
    lines = []
    for size, group in table[table["n_high_runs"] <= max_high_runs].groupby("n_high_runs"):
        mf = group[group["model"].isin(MULTIFIDELITY_MODELS)].dropna(subset=["rmse"])
        if mf.empty:
            continue
        best = mf.loc[mf["rmse"].idxmin()]
        peers = group[group["model"].isin(TREE_PEERS)]
        beaten_by_peer = [
            m for m, r in zip(peers["model"], peers["rmse"], strict=True) if r < best["rmse"]
        ]
        met = best["rmse_ratio"] <= ratio and best["rmse_diff_high"] < 0 and not beaten_by_peer
        ratio_text = _interval(*best[["rmse_ratio", "rmse_ratio_low", "rmse_ratio_high"]])
        diff_text = _interval(*best[["rmse_diff", "rmse_diff_low", "rmse_diff_high"]])
        peers_text = f"; lower RMSE: {', '.join(beaten_by_peer)}" if beaten_by_peer else ""
        lines.append(
            f"- {int(size)} high-fidelity runs: best multi-fidelity model {best['model']}, "
            f"RMSE ratio to {reference} {ratio_text}, difference {diff_text}{peers_text}"
            f" -> goal {'met' if met else 'not met'}"
        )
    return lines


def curve_markdown(table: pd.DataFrame, reference: str) -> str:
    """Per pair: the curve (value [95 % by-run bootstrap interval]) and the goal lines."""
    parts = [
        "# Multi-fidelity surrogates",
        "",
        "Test RMSE and NLPD are means over seeds (each seed draws other high-fidelity "
        "training runs); intervals are 95 % by-run bootstrap intervals over the "
        f"high-fidelity test runs, paired across models. `ratio` and `diff` are against "
        f"`{reference}` at the same runs; a model beats it only when the interval of the "
        "difference is below zero (`beats`). Simulation cost per point: `cost.parquet` "
        "beside this table (timings, kept out of it).",
    ]
    for pair, group in table.groupby("pair", sort=True):
        view = pd.DataFrame(
            {
                "model": group["model"],
                "high runs": group["n_high_runs"],
                "low runs": group["n_low_runs"],
                "RMSE": [
                    _interval(*r)
                    for r in group[["rmse", "rmse_low", "rmse_high"]].itertuples(index=False)
                ],
                "NLPD": [
                    _interval(*r)
                    for r in group[["nlpd", "nlpd_low", "nlpd_high"]].itertuples(index=False)
                ],
                "coverage95": group["coverage95"].round(3),
                "ratio": [
                    _interval(*r)
                    for r in group[["rmse_ratio", "rmse_ratio_low", "rmse_ratio_high"]].itertuples(
                        index=False
                    )
                ],
                "diff": [
                    _interval(*r)
                    for r in group[["rmse_diff", "rmse_diff_low", "rmse_diff_high"]].itertuples(
                        index=False
                    )
                ],
                "beats": group["beats_reference"],
                "seed sd": group["rmse_seed_sd"].round(3),
            }
        ).sort_values(["high runs", "model"])
        parts += ["", f"## {pair}", "", markdown_table(view), ""]
        parts += goal_verdict(group, reference) or ["- no point with <= 20 high-fidelity runs"]
    return "\n".join(parts) + "\n"
