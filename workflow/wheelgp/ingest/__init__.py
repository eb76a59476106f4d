"""Stage 2, ingest: validated raw runs or tables -> tidy Parquet + an ingest report."""

from wheelgp.ingest.report import ingest_report
from wheelgp.ingest.runs import IngestError, IngestResult, discover_runs, ingest_runs, read_run
from wheelgp.ingest.table import ingest_table

__all__ = [
    "IngestError",
    "IngestResult",
    "discover_runs",
    "ingest_report",
    "ingest_runs",
    "ingest_table",
    "read_run",
]
