"""New runs for the surrogate from files: the ingest contract, checked as ingest checks it.

One file per run (CSV or Parquet; the run id is the file stem), given as files
or folders. Every problem is one line naming the file, and where it applies the
row and the column (the messages of :mod:`wheelgp.ingest.runs`, whose readers
are reused here); the target and the leak columns may be absent, since a new
run has not been simulated.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pandas as pd

from wheelgp.contract import (
    HEIGHT_MAP_COLUMNS,
    HEIGHT_MAP_LIST_COLUMN,
    KINEMATIC_COLUMNS,
    RUN_ID,
    STEP,
)
from wheelgp.ingest.runs import RUN_SUFFIXES, IngestError, _height_map, numeric_column, read_arrow
from wheelgp.surrogate.model import SurrogateError

__all__ = ["collect_run_files", "read_new_runs"]


def _as_predict(error: Exception) -> SurrogateError:
    message = str(error)
    if message.startswith("ingest: "):
        message = "predict: " + message[len("ingest: ") :]
    return SurrogateError(message)


def collect_run_files(paths: Iterable) -> dict[str, Path]:
    """Run id -> file for the given files and folders (a folder: its .csv/.parquet files)."""
    runs: dict[str, Path] = {}
    for given in paths:
        path = Path(given)
        if path.is_dir():
            files = sorted(p for p in path.iterdir() if p.suffix.lower() in RUN_SUFFIXES)
            if not files:
                raise SurrogateError(f"predict: no run files (.csv/.parquet) in {path}")
        elif path.is_file():
            files = [path]
        else:
            raise SurrogateError(f"predict: {path}: no such file or folder")
        for file in files:
            if file.stem in runs:
                raise SurrogateError(
                    f"predict: duplicate run id {file.stem!r}: {runs[file.stem]} and {file}"
                )
            runs[file.stem] = file
    return runs


def read_new_run(path: Path, columns: list[str], needs_height_map: bool):
    """``(frame, height maps or None)`` of one run file, checked against the contract."""
    try:
        table = read_arrow(path)
        allowed = set(KINEMATIC_COLUMNS) | {HEIGHT_MAP_LIST_COLUMN, *HEIGHT_MAP_COLUMNS}
        seen = set()
        for name in table.column_names:
            if name in seen:
                raise IngestError(f"ingest: {path} column {name}: appears twice")
            seen.add(name)
            if name not in allowed:
                close = difflib.get_close_matches(name, KINEMATIC_COLUMNS, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                raise IngestError(
                    f"ingest: {path} column {name}: not a column of the contract{hint}"
                )
        for name in columns:
            if name not in seen:
                raise IngestError(f"ingest: {path} column {name}: missing")
        if table.num_rows == 0:
            raise IngestError(f"ingest: {path}: no rows")
        frame = pd.DataFrame({c: numeric_column(path, c, table.column(c)) for c in columns})
        maps = _height_map(path, table) if needs_height_map else None
    except IngestError as error:
        raise _as_predict(error) from None
    frame.insert(0, STEP, np.arange(len(frame), dtype=np.int32))
    frame.insert(0, RUN_ID, path.stem)
    return frame, maps


def read_new_runs(paths: Iterable, surrogate) -> tuple[pd.DataFrame, np.ndarray | None]:
    """Every run of ``paths`` as one frame (run_id, step, the surrogate's raw columns)."""
    runs = collect_run_files(paths)
    frames, maps = [], []
    for run_id in sorted(runs):
        frame, run_maps = read_new_run(
            runs[run_id], surrogate.raw_columns, surrogate.needs_height_map
        )
        frames.append(frame)
        maps.append(run_maps)
    table = pd.concat(frames, ignore_index=True)
    return table, (np.concatenate(maps) if surrogate.needs_height_map else None)
