"""Read and validate raw run files (the contract of docs/architecture.md section 3).

One file per simulation run, CSV or Parquet; the run id is the file stem.
Every problem is reported as one line that names the file, and where it
applies the row and the column, e.g.::

    ingest: data/raw/scm/run_0042.csv row 17 column velocity_x: 'abc' is not a number

Rows are counted from 1 over the data rows (for CSV, line = row + 1 because
of the header). Raw files are only ever opened for reading.
"""

from __future__ import annotations

import csv
import difflib
import glob as globlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from wheelgp.contract import (
    HEIGHT_MAP_COLUMNS,
    HEIGHT_MAP_LIST_COLUMN,
    HEIGHT_MAP_SIZE,
    KINEMATIC_COLUMNS,
    RUN_ID,
    STEP,
)
from wheelgp.errors import WheelgpError
from wheelgp.io import atomic_path

RUN_SUFFIXES = (".csv", ".parquet", ".pq")
#: Beyond this magnitude a value's square overflows float64 (variances, distances, kernels
#: turn infinite), so no column may hold it whatever its units.
MAX_MAGNITUDE = 1e150
HEIGHT_MAP_TYPE = pa.list_(pa.float32(), HEIGHT_MAP_SIZE)
HEIGHT_MAP_SCHEMA = pa.schema(
    [(RUN_ID, pa.string()), (STEP, pa.int32()), (HEIGHT_MAP_LIST_COLUMN, HEIGHT_MAP_TYPE)]
)


class IngestError(WheelgpError):
    """Bad input: the message names the file, row and column."""


# ---------------------------------------------------------------------------------------------
# discovery


def discover_runs(folder: str | Path, pattern: str = "*.parquet", key: str = "") -> dict[str, Path]:
    """Map run id (file stem) -> path for the files in ``folder`` matching ``pattern``.

    ``key`` is the config key that named the folder, quoted in errors.
    """
    folder = Path(folder)
    where = f" ({key})" if key else ""
    if not folder.is_dir():
        raise IngestError(f"ingest: folder {folder} does not exist{where}")
    paths = sorted(
        Path(p)
        for p in globlib.glob(str(folder / pattern), recursive=True)
        if Path(p).is_file() and Path(p).suffix.lower() in RUN_SUFFIXES
    )
    if not paths:
        raise IngestError(
            f"ingest: no run files (.csv/.parquet) match {pattern!r} in {folder}{where}"
        )
    runs: dict[str, Path] = {}
    for path in paths:
        if path.stem in runs:
            raise IngestError(
                f"ingest: duplicate run id {path.stem!r}: {runs[path.stem]} and {path}"
            )
        runs[path.stem] = path
    return runs


# ---------------------------------------------------------------------------------------------
# one file


def read_arrow(path: str | Path) -> pa.Table:
    """A CSV or Parquet file as an Arrow table; a malformed CSV row is named by its line."""
    path = Path(path)
    try:
        if path.stat().st_size == 0:
            raise IngestError(f"ingest: {path}: cannot read the file (empty file)")
        if path.suffix.lower() == ".csv":
            return _read_csv(path)
        return pq.read_table(path)
    except (pa.ArrowException, OSError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise IngestError(f"ingest: {path}: cannot read the file ({reason[:200]})") from None


def _read_csv(path: Path) -> pa.Table:
    from wheelgp.ingest.sources import check_csv_head

    check_csv_head(path)  # encoding, separator, repeated header names: said as such
    try:
        return pacsv.read_csv(path)
    except pa.ArrowInvalid as exc:
        if "CSV parse error" not in str(exc):
            raise
        error = exc
    # Only on error: find the first row whose field count differs from the header's.
    try:
        with open(path, newline="", encoding="utf-8", errors="replace") as handle:
            reader = csv.reader(handle)
            header = next(reader, [])
            for row in reader:
                if row and len(row) != len(header):
                    line = reader.line_num
                    raise IngestError(
                        f"ingest: {path} row {line - 1} (line {line}): {len(row)} fields,"
                        f" expected {len(header)} (the header's)"
                    )
    except csv.Error:
        pass
    raise error


def _row(path: Path, index: int) -> str:
    """1-based data row, plus the file line for CSV."""
    line = f" (line {index + 2})" if path.suffix.lower() == ".csv" else ""
    return f"row {index + 1}{line}"


def _check_columns(path: Path, names: list[str], expected: Iterable[str]) -> None:
    expected = list(expected)
    allowed = set(expected) | {HEIGHT_MAP_LIST_COLUMN} | set(HEIGHT_MAP_COLUMNS)
    seen = set()
    for name in names:
        if name in seen:
            raise IngestError(f"ingest: {path} column {name}: appears twice")
        seen.add(name)
    missing = [c for c in expected if c not in seen]
    for name in names:
        if name not in allowed:
            close = difflib.get_close_matches(name, missing or expected, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise IngestError(f"ingest: {path} column {name}: not a column of the contract{hint}")
    if missing:
        raise IngestError(f"ingest: {path} column {missing[0]}: missing")
    has_list = HEIGHT_MAP_LIST_COLUMN in seen
    hm_columns = [c for c in names if c.startswith("hm_")]
    if has_list and hm_columns:
        raise IngestError(
            f"ingest: {path}: both a {HEIGHT_MAP_LIST_COLUMN!r} column and hm_ columns;"
            " use one height-map layout"
        )
    if not has_list:
        hm_missing = [c for c in HEIGHT_MAP_COLUMNS if c not in seen]
        if hm_missing:
            raise IngestError(
                f"ingest: {path} column {hm_missing[0]}: missing"
                f" ({len(hm_missing)} of {HEIGHT_MAP_SIZE} height-map columns absent)"
            )


def numeric_column(
    path: Path,
    name: str,
    column: pa.ChunkedArray,
    bound: tuple[float, str] | None = None,
    booleans: bool = False,
) -> np.ndarray:
    """``column`` as float64, or an error naming the first cell that is not a finite number.

    A magnitude beyond :data:`MAX_MAGNITUDE`, or beyond ``bound = (limit, config key)``,
    is an error too. A true/false column is an error unless ``booleans`` (then 0/1).
    """
    if pa.types.is_boolean(column.type) and not booleans:
        raise IngestError(
            f"ingest: {path} column {name}: true/false values (bool), expected numbers"
        )
    if pa.types.is_boolean(column.type) and not column.null_count:
        values = column.to_numpy(zero_copy_only=False).astype(np.float64)
    elif pa.types.is_integer(column.type) or pa.types.is_floating(column.type):
        values = column.to_numpy(zero_copy_only=False).astype(np.float64)
    elif pa.types.is_null(column.type):
        raise IngestError(f"ingest: {path} {_row(path, 0)} column {name}: empty value")
    else:
        raw = column.to_pandas()
        values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=np.float64)
        bad = np.flatnonzero(np.isnan(values) & raw.notna().to_numpy())
        if bad.size:
            i = int(bad[0])
            raise IngestError(
                f"ingest: {path} {_row(path, i)} column {name}: {raw.iloc[i]!r} is not a number"
            )
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        what = "empty or NaN value" if np.isnan(values[i]) else f"{values[i]} is not finite"
        raise IngestError(f"ingest: {path} {_row(path, i)} column {name}: {what}")
    _check_magnitude(path, name, values, bound)
    return values


def _check_magnitude(path: Path, name: str, values: np.ndarray, bound) -> None:
    limit, key = bound if bound is not None else (MAX_MAGNITUDE, None)
    limit = min(limit, MAX_MAGNITUDE, float(np.finfo(values.dtype).max))
    big = np.flatnonzero(np.abs(values) > limit)
    if not big.size:
        return
    i = np.unravel_index(int(big[0]), values.shape)
    value = float(values[i])
    if limit < MAX_MAGNITUDE:
        why = f"is beyond the plausible magnitude {limit:g} ({key})"
    else:
        why = f"is too large to stay finite after arithmetic (|value| > {MAX_MAGNITUDE:g})"
    column = name if values.ndim == 1 else f"{name}[{int(i[1])}]"
    raise IngestError(f"ingest: {path} {_row(path, int(i[0]))} column {column}: {value:g} {why}")


def _height_map(path: Path, table: pa.Table, bound=None) -> np.ndarray:
    if HEIGHT_MAP_LIST_COLUMN in table.column_names:
        column = table.column(HEIGHT_MAP_LIST_COLUMN).combine_chunks()
        is_list = pa.types.is_list(column.type) or pa.types.is_fixed_size_list(column.type)
        if not is_list or not (
            pa.types.is_floating(column.type.value_type)
            or pa.types.is_integer(column.type.value_type)
        ):
            raise IngestError(
                f"ingest: {path} column {HEIGHT_MAP_LIST_COLUMN}: expected a list of"
                f" {HEIGHT_MAP_SIZE} numbers per row, got {column.type}"
            )
        if column.null_count:
            i = int(np.flatnonzero(column.is_null().to_numpy(zero_copy_only=False))[0])
            raise IngestError(
                f"ingest: {path} {_row(path, i)} column {HEIGHT_MAP_LIST_COLUMN}: empty"
            )
        lengths = (
            np.full(len(column), HEIGHT_MAP_SIZE)
            if pa.types.is_fixed_size_list(column.type)
            else column.value_lengths().to_numpy(zero_copy_only=False)
        )
        wrong = np.flatnonzero(lengths != HEIGHT_MAP_SIZE)
        if wrong.size:
            i = int(wrong[0])
            raise IngestError(
                f"ingest: {path} {_row(path, i)} column {HEIGHT_MAP_LIST_COLUMN}:"
                f" {lengths[i]} values, expected {HEIGHT_MAP_SIZE}"
            )
        flat = column.flatten().to_numpy(zero_copy_only=False).astype(np.float32, copy=False)
        maps = flat.reshape(len(column), HEIGHT_MAP_SIZE)
        bad = np.argwhere(~np.isfinite(maps))
        if bad.size:
            i, j = (int(v) for v in bad[0])
            raise IngestError(
                f"ingest: {path} {_row(path, i)} column {HEIGHT_MAP_LIST_COLUMN}[{j}]:"
                " NaN or infinite height"
            )
        _check_magnitude(path, HEIGHT_MAP_LIST_COLUMN, maps, bound)
        return maps
    return np.column_stack(
        [numeric_column(path, c, table.column(c), bound) for c in HEIGHT_MAP_COLUMNS]
    ).astype(np.float32)


@dataclass
class Run:
    run_id: str
    kinematics: pd.DataFrame  # the 18 columns, float64
    height_map: np.ndarray  # (rows, 4096) float32
    layout: str  # "list" or "columns"


def _group(column: str) -> str:
    """The column group of a contract column: force_x -> force, hm_0007 -> height_map."""
    return HEIGHT_MAP_LIST_COLUMN if column.startswith("hm_") else column.rsplit("_", 1)[0]


def read_run(
    path: str | Path, rows_per_run: int | None = None, bounds: dict[str, float] | None = None
) -> Run:
    """Read one run file and validate it against the contract.

    ``bounds`` maps a column group (``force``, ``velocity``, ..., ``height_map``) to
    the largest plausible magnitude; a value beyond it is an error naming
    ``ingest.bounds.<group>``.
    """
    bounds = bounds or {}

    def bound(group):
        return (bounds[group], f"ingest.bounds.{group}") if group in bounds else None

    path = Path(path)
    table = read_arrow(path)
    _check_columns(path, table.column_names, KINEMATIC_COLUMNS)
    if rows_per_run is not None and table.num_rows != rows_per_run:
        raise IngestError(
            f"ingest: {path}: {table.num_rows} rows, expected {rows_per_run} (rows_per_run)"
        )
    if table.num_rows == 0:
        raise IngestError(f"ingest: {path}: no rows")
    kinematics = pd.DataFrame(
        {c: numeric_column(path, c, table.column(c), bound(_group(c))) for c in KINEMATIC_COLUMNS}
    )
    layout = "list" if HEIGHT_MAP_LIST_COLUMN in table.column_names else "columns"
    maps = _height_map(path, table, bound(HEIGHT_MAP_LIST_COLUMN))
    return Run(path.stem, kinematics, maps, layout)


# ---------------------------------------------------------------------------------------------
# a dataset


@dataclass
class IngestResult:
    table: pd.DataFrame  # run_id, step, the 18 kinematic columns
    accepted: list[str] = field(default_factory=list)
    quarantined: list[dict] = field(default_factory=list)  # {run_id, file, reason}
    layouts: dict[str, int] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)  # legal but suspect, one line each
    skipped: list[dict] = field(default_factory=list)  # folder entries not run files {file, reason}


def ingest_runs(
    runs: dict[str, Path],
    height_maps_path: str | Path,
    rows_per_run: int | None = None,
    on_error: str = "fail",
    log: Callable[[str], None] | None = None,
    bounds: dict[str, float] | None = None,
) -> IngestResult:
    """Validate every run; write the height maps to ``height_maps_path`` as they are read.

    ``on_error="quarantine"`` keeps going past a bad run and lists it with the
    reason instead of raising. Height maps are streamed to Parquet one row
    group per run, so a 500-run study never holds all maps in memory.
    """
    if on_error not in ("fail", "quarantine"):
        raise ValueError(f"on_error must be 'fail' or 'quarantine', got {on_error!r}")
    frames, result = [], IngestResult(table=pd.DataFrame())
    with atomic_path(height_maps_path) as tmp, pq.ParquetWriter(tmp, HEIGHT_MAP_SCHEMA) as writer:
        for run_id in sorted(runs):
            path = runs[run_id]
            try:
                run = read_run(path, rows_per_run, bounds)
            except IngestError as exc:
                if on_error == "fail":
                    raise
                result.quarantined.append({RUN_ID: run_id, "file": str(path), "reason": str(exc)})
                if log:
                    log(f"quarantined {path}: {exc}")
                continue
            rows = len(run.kinematics)
            steps = np.arange(rows, dtype=np.int32)
            frame = run.kinematics.copy()
            frame.insert(0, STEP, steps)
            frame.insert(0, RUN_ID, run_id)
            frames.append(frame)
            writer.write_table(
                pa.table(
                    {
                        RUN_ID: pa.array([run_id] * rows, pa.string()),
                        STEP: pa.array(steps),
                        HEIGHT_MAP_LIST_COLUMN: pa.FixedSizeListArray.from_arrays(
                            pa.array(run.height_map.reshape(-1)), HEIGHT_MAP_SIZE
                        ),
                    },
                    schema=HEIGHT_MAP_SCHEMA,
                )
            )
            result.accepted.append(run_id)
            result.layouts[run.layout] = result.layouts.get(run.layout, 0) + 1
    if not frames:
        raise IngestError("ingest: every run was quarantined; nothing left to analyse")
    result.table = pd.concat(frames, ignore_index=True)
    return result


def check_target_varies(table: pd.DataFrame, target: str, where: str) -> None:
    """A target with one value over every row leaves nothing to learn: an error."""
    values = table[target].to_numpy(dtype=np.float64)
    if len(values) and np.ptp(values) == 0:
        raise IngestError(
            f"ingest: {where}: the target {target} is {values[0]:g} in all {len(values)} rows;"
            " a constant target leaves nothing to learn"
        )
