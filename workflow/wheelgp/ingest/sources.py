"""What a look at the raw files decides before any job: entries, encodings, delimiters, headers.

These checks read a folder's listing and the first bytes of a table, never whole files, so
they run on every Snakemake start at little cost. A problem that makes the data unusable is
an :class:`IngestError` naming the file (and the config key); one that is legal but suspect
is a warning line (:func:`source_warnings`).
"""

from __future__ import annotations

import codecs
import csv
import errno
import glob as globlib
import io
import os
from pathlib import Path

import pyarrow.parquet as pq

from wheelgp.ingest.runs import IngestError

#: The wheel's outputs: when one is the target, the others are outputs of the same contact, so
#: they are never inputs unless the study says so (``features.leak_columns``).
WHEEL_OUTPUTS = tuple(f"{group}_{axis}" for group in ("force", "torque") for axis in "xyz")
HEAD_BYTES = 1 << 16
EXCEL_SUFFIXES = (".xlsx", ".xlsm", ".xls", ".ods")
EXCEL_MAGIC = (b"PK\x03\x04", b"\xd0\xcf\x11\xe0")
SEPARATORS = ((";", "semicolon"), ("\t", "tab"), ("|", "pipe"))


class SourceError(IngestError):
    """A raw file that cannot be a dataset, named with its config key."""


def _where(key: str) -> str:
    return f" ({key})" if key else ""


def irregular_entries(folder: str | Path, pattern: str) -> list[tuple[Path, str]]:
    """Entries matching ``pattern`` with a run-file suffix that are not regular files."""
    from wheelgp.ingest.runs import RUN_SUFFIXES

    found = []
    for name in sorted(globlib.glob(str(Path(folder) / pattern), recursive=True)):
        path = Path(name)
        if path.suffix.lower() not in RUN_SUFFIXES or path.is_file():
            continue
        if path.is_dir():
            found.append((path, "a directory, not a run file"))
            continue
        try:
            os.stat(path)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                found.append((path, "a symbolic link loop"))
            elif path.is_symlink():
                found.append((path, f"a dangling symbolic link (to {os.readlink(path)})"))
            else:
                found.append((path, f"unreadable ({exc.strerror})"))
            continue
        found.append((path, "not a regular file"))
    return found


def check_run_entries(folder, pattern, on_error: str, key: str = "") -> list[dict]:
    """Entries of a run folder that are not run files: an error, or (listed) skipped.

    A dangling link or a link loop names a run whose data is gone: an error unless
    ``on_error`` is ``quarantine``. A directory is skipped. Returns what is skipped, each
    ``{file, reason}``, for the ingest report and a warning line.
    """
    skipped = []
    for path, reason in irregular_entries(folder, pattern):
        broken = "link" in reason or "unreadable" in reason
        if broken and on_error == "fail":
            raise SourceError(f"ingest: {path}: {reason}; the run cannot be read{_where(key)}")
        skipped.append({"file": str(path), "reason": reason})
    return skipped


def check_run_heads(folder, pattern, key: str = "") -> None:
    """The first bytes of every CSV run file: encoding, separator and header names.

    A run folder written with another separator or encoding is wrong in every file, and
    its first bytes say so: it fails before any job, naming the first such file.
    """
    for name in sorted(globlib.glob(str(Path(folder) / pattern), recursive=True)):
        path = Path(name)
        if path.suffix.lower() == ".csv" and path.is_file():
            try:
                check_csv_head(path)
            except SourceError as exc:
                raise SourceError(f"{exc}{_where(key)}") from None


def check_text_head(path: Path, head: bytes) -> None:
    """The first bytes of a CSV file: UTF-8 text (or an error saying which encoding it is)."""
    for bom, name in (
        (codecs.BOM_UTF32_LE, "UTF-32"),
        (codecs.BOM_UTF32_BE, "UTF-32"),
        (codecs.BOM_UTF16_LE, "UTF-16"),
        (codecs.BOM_UTF16_BE, "UTF-16"),
    ):
        if head.startswith(bom):
            raise SourceError(
                f"ingest: {path}: {name}-encoded text (byte-order mark); save it as UTF-8"
            )
    if head.startswith(EXCEL_MAGIC):
        raise SourceError(
            f"ingest: {path}: an Excel/ZIP file, not CSV text; export it as CSV or Parquet"
        )
    if b"\x00" in head:
        raise SourceError(
            f"ingest: {path}: holds NUL bytes (UTF-16 text or a binary file), not UTF-8 CSV;"
            " save it as UTF-8"
        )
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        if exc.start < len(head) - 4:  # not merely a character cut at the end of the head
            byte = head[exc.start]
            raise SourceError(
                f"ingest: {path}: not UTF-8 text (byte 0x{byte:02x} at offset {exc.start});"
                " save it as UTF-8"
            ) from None


def csv_header(path: Path, head: bytes) -> list[str]:
    """The header's field names; an error if the file looks separated by something else."""
    text = head.decode("utf-8", errors="replace").lstrip("\ufeff")
    first = text.splitlines()[0] if text else ""
    fields = next(csv.reader(io.StringIO(first)), [])
    if len(fields) <= 1:
        counts = [(first.count(sep), name) for sep, name in SEPARATORS]
        count, name = max(counts)
        if count:
            raise SourceError(
                f"ingest: {path}: the header has no commas but {count} {name}s: it looks"
                f" {name}-separated; write it comma-separated"
            )
    return fields


def duplicate_name(names: list[str]) -> str | None:
    seen = set()
    for name in names:
        if name in seen:
            return name
        seen.add(name)
    return None


def check_csv_head(path: Path) -> list[str]:
    """Encoding, separator and header of a CSV file, from its first bytes."""
    with open(path, "rb") as handle:
        head = handle.read(HEAD_BYTES)
    if not head:
        return []
    check_text_head(path, head)
    names = csv_header(path, head)
    twice = duplicate_name(names)
    if twice is not None:
        raise SourceError(f"ingest: {path} column {twice}: appears twice in the header")
    return names


def check_table_file(path: str | Path, key: str = "") -> list[str]:
    """A table dataset's file, by a look at it: its column names (``[]`` when empty)."""
    path = Path(path)
    where = _where(f"{key}.path" if key else "")
    if path.is_dir():
        raise SourceError(f"ingest: table {path} is a directory, not a table file{where}")
    if not path.is_file():
        if key:
            raise SourceError(f"config: {key}.path: {path} does not exist")
        raise SourceError(f"ingest: table {path} does not exist")
    if path.stat().st_size == 0:
        return []
    with open(path, "rb") as handle:
        magic = handle.read(4)
    if path.suffix.lower() in EXCEL_SUFFIXES or magic in EXCEL_MAGIC:
        raise SourceError(
            f"ingest: table {path}: Excel workbooks are not supported; export the sheet as CSV"
            f" or Parquet{where}"
        )
    if path.suffix.lower() == ".csv":
        return check_csv_head(path)
    try:
        names = pq.read_schema(path).names
    except Exception:  # unreadable Parquet: the ingest job names the reason
        return []
    twice = duplicate_name(names)
    if twice is not None:
        raise SourceError(f"ingest: {path} column {twice}: appears twice")
    return names


def wheel_siblings(target: str, leak_columns, exclude=(), include=None) -> list[str]:
    """Wheel outputs other than ``target`` that would stay inputs (none unless it is one)."""
    if target not in WHEEL_OUTPUTS:
        return []
    kept = [c for c in WHEEL_OUTPUTS if c != target and c not in leak_columns]
    kept = [c for c in kept if c not in exclude]
    return [c for c in kept if include is None or c in include]


def default_leak_columns(target: str) -> list[str]:
    """The wheel outputs other than ``target`` (its default leak list)."""
    return [c for c in WHEEL_OUTPUTS if c != target]


def check_sources(config: dict) -> tuple[list[str], dict[str, list[dict]]]:
    """Every check of this module on a validated study.

    Returns the warning lines and, per run dataset, the entries skipped (``{file, reason}``).
    """
    warnings = []
    skipped_all = {}
    features = config["features"]
    on_error = config["ingest"]["on_error"]
    for name, entry in config["datasets"].items():
        if "runs" in entry:
            key = f"datasets.{name}.runs.folder"
            folder, pattern = entry["runs"]["folder"], entry["runs"]["glob"]
            skipped = check_run_entries(folder, pattern, on_error, key)
            if on_error == "fail":  # else the ingest job quarantines such a run
                check_run_heads(folder, pattern, key)
            skipped_all[name] = skipped
            for item in skipped:
                warnings.append(f"ingest: {item['file']}: {item['reason']}; skipped ({key})")
        if "table" in entry:
            table = entry["table"]
            names = check_table_file(table["path"], f"datasets.{name}.table")
            if names:
                _check_table_candidates(name, table, names, features)
    runs_target = config["target"]
    if any("table" not in e for e in config["datasets"].values()):
        siblings = wheel_siblings(
            runs_target, features["leak_columns"], features["exclude"], features["include"]
        )
        if siblings:
            warnings.append(
                f"config: features.leak_columns: {', '.join(siblings)} (wheel outputs, like the"
                f" target {runs_target}) stay inputs and may leak the target; leave"
                " leak_columns unset to exclude them"
            )
    return warnings, skipped_all


def _check_table_candidates(name: str, table: dict, names: list[str], features: dict) -> None:
    """A table whose header leaves no candidate input column fails before any job."""
    dropped = {table["target"], table["group"], *features["leak_columns"], *features["exclude"]}
    candidates = [c for c in names if c not in dropped]
    if features["include"] is not None:
        candidates = [c for c in candidates if c in features["include"]]
    if not candidates:
        raise SourceError(
            f"features: datasets.{name}: no candidate input column in {table['path']} (columns"
            f" {', '.join(names)}; the target, group, features.leak_columns, features.exclude"
            " and features.include leave none)"
        )
