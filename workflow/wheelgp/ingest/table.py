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
import pyarrow as pa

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
    from wheelgp.ingest.sources import check_table_file, duplicate_name

    path = Path(path)
    check_table_file(path, key)  # a directory, Excel, encoding, separator, repeated names
    table = read_arrow(path)
    names = table.column_names
    twice = duplicate_name(names)
    if twice is not None:
        raise IngestError(f"ingest: {path} column {twice}: appears twice")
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
    flags = [c for c in columns if pa.types.is_boolean(table.column(c).type)]
    if on_error == "fail":
        frame = pd.DataFrame(
            {c: numeric_column(path, c, table.column(c), booleans=True) for c in columns}
        )
    else:
        frame = pd.DataFrame(
            {
                c: pd.to_numeric(table.column(c).to_pandas().astype(object), errors="coerce")
                for c in columns
            }
        ).astype(np.float64)
    group_missing = np.zeros(table.num_rows, dtype=bool)
    if group is None:
        ids = pd.Series([f"row_{i:06d}" for i in range(table.num_rows)])
    else:
        raw = table.column(group).to_pandas()
        group_missing = (raw.isna() | (raw.astype(str).str.strip() == "")).to_numpy()
        if group_missing.any() and on_error == "fail":
            i = int(np.flatnonzero(group_missing)[0])
            line = f" (line {i + 2})" if path.suffix.lower() == ".csv" else ""
            where = f" ({key}.group)" if key else ""
            raise IngestError(
                f"ingest: {path} row {i + 1}{line} column {group}: empty group value{where}"
            )
        ids = raw.astype(str).where(~group_missing, "")
    frame.insert(0, STEP, ids.groupby(ids).cumcount().astype(np.int32).to_numpy())
    frame.insert(0, RUN_ID, ids.to_numpy())

    result = IngestResult(table=frame)
    result.warnings = [
        f"ingest: {path} column {c}: true/false values (bool), read as 0/1" for c in flags
    ]
    values = frame[columns].to_numpy()
    finite = np.isfinite(values) & (np.abs(values) <= MAX_MAGNITUDE)
    finite = np.column_stack([finite, ~group_missing])
    labels = [*columns, group]
    bad = np.flatnonzero(~finite.all(axis=1))
    if bad.size:
        result.quarantined = [
            {
                RUN_ID: frame[RUN_ID].iat[i],
                "file": str(path),
                "reason": f"row {i + 1} column {labels[int(np.argmin(finite[i]))]}:"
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
