"""Positional statistics per column: the thesis's Tables 3.1 and 3.2."""

from __future__ import annotations

import pandas as pd

from wheelgp.contract import RUN_ID, STEP

STATISTICS = ("mean", "std", "min", "median", "max")


def positional_statistics(table: pd.DataFrame) -> pd.DataFrame:
    """One row per numeric column (in table order): mean, std, min, median, max.

    ``std`` is the sample standard deviation (ddof=1), as pandas' ``describe``
    reports it and as the thesis's tables were made.
    """
    numeric = table.drop(columns=[c for c in (RUN_ID, STEP) if c in table.columns])
    stats = pd.DataFrame(
        {
            "mean": numeric.mean(),
            "std": numeric.std(ddof=1),
            "min": numeric.min(),
            "median": numeric.median(),
            "max": numeric.max(),
        }
    )
    stats.index.name = "column"
    return stats.reset_index()
