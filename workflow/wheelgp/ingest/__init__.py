"""Stage 2, ingest: validated raw runs or tables -> tidy Parquet + an ingest report."""

from wheelgp.ingest.dataset import ingest_dataset
from wheelgp.ingest.report import ingest_report, quarantine_summary
from wheelgp.ingest.runs import (
    MAX_MAGNITUDE,
    IngestError,
    IngestResult,
    discover_runs,
    ingest_runs,
    read_arrow,
    read_run,
)
from wheelgp.ingest.table import ingest_table

__all__ = [
    "MAX_MAGNITUDE",
    "IngestError",
    "IngestResult",
    "discover_runs",
    "ingest_dataset",
    "ingest_report",
    "ingest_runs",
    "ingest_table",
    "quarantine_summary",
    "read_arrow",
    "read_run",
]
