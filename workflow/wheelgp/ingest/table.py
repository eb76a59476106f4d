"""Plain tables as datasets: any CSV/Parquet with a target column.

So the kernel-search methods can be studied on data that is not wheel data,
a table becomes the same tidy shape as ingested runs: ``run_id`` is the
value of the optional group column (rows of one group never straddle the
split) or one id per row, ``step`` counts rows within a group.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.ingest.runs import MAX_MAGNITUDE, IngestError, IngestResult, numeric_column, read_arrow


def ingest_table(
    path: str | Path,
    target: str,
    group: str | None = None,
    on_error: str = "fail",
    key: str = "",
) -> IngestResult:
    """Read a table dataset; every other column must be numeric.

    With ``on_error="quarantine"`` a row holding a missing, non-numeric or
    too large value is dropped and listed (as ``row N``) instead of failing.
    ``key`` is the config entry of the table (``datasets.<name>.table``):
    errors name ``<key>.path``, ``<key>.target`` or ``<key>.group``.
    """
    path = Path(path)
    if not path.is_file():
        where = f" ({key}.path)" if key else ""
        raise IngestError(f"ingest: table {path} does not exist{where}")
    table = read_arrow(path)
    names = table.column_names
    for role, name in (("target", target), ("group", group)):
        if name is not None and name not in names:
            where = f", {key}.{role}" if key else ""
            raise IngestError(f"ingest: {path} column {name}: missing (the {role} column{where})")
    reserved = [c for c in (RUN_ID, STEP) if c in names and c != group]
    if reserved:
        raise IngestError(f"ingest: {path} column {reserved[0]}: name reserved by the pipeline")
    if table.num_rows == 0:
        raise IngestError(f"ingest: {path}: no rows")

    columns = [c for c in names if c != group]
    if on_error == "fail":
        frame = pd.DataFrame({c: numeric_column(path, c, table.column(c)) for c in columns})
    else:
        frame = pd.DataFrame(
            {c: pd.to_numeric(table.column(c).to_pandas(), errors="coerce") for c in columns}
        ).astype(np.float64)
    if group is None:
        ids = pd.Series([f"row_{i:06d}" for i in range(table.num_rows)])
    else:
        ids = table.column(group).to_pandas().astype(str)
    frame.insert(0, STEP, ids.groupby(ids).cumcount().astype(np.int32).to_numpy())
    frame.insert(0, RUN_ID, ids.to_numpy())

    result = IngestResult(table=frame)
    values = frame[columns].to_numpy()
    finite = np.isfinite(values) & (np.abs(values) <= MAX_MAGNITUDE)
    bad = np.flatnonzero(~finite.all(axis=1))
    if bad.size:
        result.quarantined = [
            {
                RUN_ID: frame[RUN_ID].iat[i],
                "file": str(path),
                "reason": f"row {i + 1} column {columns[int(np.argmin(finite[i]))]}:"
                " missing, not a number or too large to stay finite",
            }
            for i in bad
        ]
        result.table = frame.drop(index=bad).reset_index(drop=True)
        if result.table.empty:
            raise IngestError(f"ingest: {path}: every row was quarantined")
    result.accepted = sorted(result.table[RUN_ID].unique())
    result.layouts = {"table": 1}
    return result
