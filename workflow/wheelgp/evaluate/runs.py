"""What each test run is like: the regime descriptors of the per-run table.

A result over a handful of test runs can hinge on one or two of them (a
hard-braking run, say). The per-run table puts each run's error beside a
few numbers that say what kind of run it was: its rows, the spread of the
target, and the spread of every angular-velocity input (the wheel's
commanded motion; a braking or accelerating wheel has a wide one).
"""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd

from wheelgp.contract import RUN_ID

#: Inputs whose within-run spread describes a run's regime (by name prefix).
REGIME_PREFIXES = ("angular_velocity",)


def run_regimes(frame: pd.DataFrame, target: str, feature_columns: Sequence[str]) -> pd.DataFrame:
    """One row per run: ``run_id, rows, <target>_mean, <target>_std, <input>_std ...``.

    The inputs are the ``feature_columns`` named with a prefix of
    :data:`REGIME_PREFIXES`; standard deviations are the population ones
    (``ddof=0``) over the run's rows. Sorted by run id.
    """
    if RUN_ID not in frame.columns:
        raise ValueError(f"run regimes: the table has no {RUN_ID!r} column")
    inputs = [c for c in feature_columns if c.startswith(REGIME_PREFIXES)]
    groups = frame.assign(**{RUN_ID: frame[RUN_ID].astype(str)}).groupby(RUN_ID, sort=True)
    out = pd.DataFrame({"rows": groups.size()})
    out[f"{target}_mean"] = groups[target].mean()
    out[f"{target}_std"] = groups[target].std(ddof=0)
    for column in inputs:
        out[f"{column}_std"] = groups[column].std(ddof=0)
    return out.reset_index()
