"""The ingest of one dataset entry of a study: its table, or its run files, into one tidy table."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

from wheelgp.contract import RUN_ID, STEP
from wheelgp.ingest.runs import IngestError, IngestResult, check_target_varies, ingest_runs
from wheelgp.ingest.table import ingest_table
from wheelgp.io import write_parquet


def ingest_dataset(
    name: str,
    entry: Mapping,
    runs: Mapping[str, Path] | None,
    height_maps_path: str | Path,
    *,
    target: str,
    rows_per_run: int | None,
    on_error: str,
    bounds: dict[str, float] | None,
    skipped: Iterable[dict] = (),
    log: Callable[[str], None] | None = None,
    notify: Callable[[str], None] | None = None,
) -> IngestResult:
    """Validate dataset ``name`` (``entry``, its block of a validated study).

    A table entry reads ``entry["table"]`` and writes an empty height-map file to
    ``height_maps_path``; otherwise ``runs`` (run id -> file) are read and their height
    maps streamed there. ``skipped`` are the folder entries the workflow's front passed
    over (``{file, reason}``). ``notify`` gets one line per warning and skipped entry
    before the target is checked: a target with one value over every row is an error,
    which leaves no height-map file behind.
    """
    if "table" in entry:
        table = entry["table"]
        result = ingest_table(
            table["path"],
            table["target"],
            table["group"],
            on_error=on_error,
            key=f"datasets.{name}.table",
        )
        write_parquet(result.table.iloc[:0][[RUN_ID, STEP]], height_maps_path)
    else:
        result = ingest_runs(
            dict(runs), height_maps_path, rows_per_run, on_error, log=log, bounds=bounds
        )
    result.skipped = list(skipped)
    if notify is not None:
        for line in result.warnings:
            notify(line)
        for item in result.skipped:
            notify(f"ingest: {item['file']}: {item['reason']}; skipped")
    try:
        check_target_varies(result.table, target, f"datasets.{name}")
    except IngestError:
        Path(height_maps_path).unlink(missing_ok=True)  # a failed ingest leaves no file
        raise
    return result
