"""Deterministic, atomic file output.

Every table the pipeline caches is written sorted, without an index, to a
temporary file in the destination folder and renamed into place, so a killed
job never leaves a file that looks complete and equal inputs give equal
contents. Files get the permissions the umask gives (0644 under umask 022), not
the 0600 of a bare ``mkstemp``; a temporary file left by a killed job is
removed the next time that output is written.
"""

from __future__ import annotations

import glob
import json
import os
import tempfile
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq


def _file_mode() -> int:
    """0o666 less the process umask: what ``open()`` would give a new file."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def temporary_files(path: str | os.PathLike) -> list[Path]:
    """The temporary files :func:`atomic_path` uses (or left behind) for ``path``."""
    path = Path(path)
    return sorted(path.parent.glob(f".{glob.escape(path.name)}.*.tmp"))


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    Leftovers of an earlier, killed write of ``path`` are removed first (one
    job writes one output, so no live writer owns them).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    for stale in temporary_files(path):
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.fchmod(fd, _file_mode())
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_parquet(
    df: pd.DataFrame, path: str | os.PathLike, sort_by: Sequence[str] | None = None
) -> None:
    """Write ``df`` as Parquet, sorted by ``sort_by``, without an index, atomically."""
    if sort_by:
        df = df.sort_values(list(sort_by), kind="stable")
    df = df.reset_index(drop=True)
    table = pa.Table.from_pandas(df, preserve_index=False)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def write_table(table: pa.Table, path: str | os.PathLike) -> None:
    """Write an Arrow table as Parquet atomically."""
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def write_csv(df: pd.DataFrame, path: str | os.PathLike, **kwargs) -> None:
    with atomic_path(path) as tmp:
        df.to_csv(tmp, index=False, **kwargs)


def write_text(text: str, path: str | os.PathLike) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(obj, path: str | os.PathLike) -> None:
    write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n", path)


def read_json(path: str | os.PathLike):
    return json.loads(Path(path).read_text())


def markdown_table(df: pd.DataFrame, floatfmt: str = ".4g", index: bool = False) -> str:
    """Render ``df`` as a GitHub Markdown table (no ``tabulate`` dependency)."""
    frame = df.reset_index() if index else df

    def cell(v) -> str:
        if isinstance(v, float):
            return format(v, floatfmt)
        return str(v)

    header = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "|" + "|".join(" --- " for _ in frame.columns) + "|"
    rows = ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join([header, rule, *rows]) + "\n"
