"""The ingest report: what was read, what was kept, what was quarantined and why."""

from __future__ import annotations

import pandas as pd

from wheelgp.contract import RUN_ID
from wheelgp.ingest.runs import IngestResult
from wheelgp.io import markdown_table


def quarantine_summary(dataset: str, result: IngestResult, report: str, shown: int = 3) -> str:
    """One line for the terminal: how many runs (rows) were set aside, the first few, where."""
    ids = [q[RUN_ID] for q in result.quarantined]
    first = ", ".join(ids[:shown]) + (", ..." if len(ids) > shown else "")
    unit = "rows" if result.layouts.get("table") else "runs"
    total = len(ids) + (len(result.table) if unit == "rows" else len(result.accepted))
    return (
        f"ingest: datasets.{dataset}: {len(ids)} of {total} {unit} quarantined ({first});"
        f" reasons in {report}"
    )


def ingest_report(dataset: str, source: str, result: IngestResult) -> tuple[dict, str]:
    """A JSON-able summary and its Markdown rendering."""
    rows = result.table.groupby(RUN_ID).size()
    summary = {
        "dataset": dataset,
        "source": source,
        "runs_accepted": len(result.accepted),
        "runs_quarantined": len(result.quarantined),
        "rows": int(len(result.table)),
        "rows_per_run": {"min": int(rows.min()), "max": int(rows.max())},
        "columns": [c for c in result.table.columns],
        "layouts": dict(sorted(result.layouts.items())),
        "quarantined": result.quarantined,
    }
    if result.skipped:
        summary["skipped"] = result.skipped
    if source == "table":
        grouped = rows.max() > 1 or result.table[RUN_ID].str.startswith("row_").sum() == 0
        unit = "groups" if grouped else "rows"
        lines = [
            f"# Ingest report: {dataset}",
            "",
            "* source: table",
            f"* rows accepted: {summary['rows']}",
            f"* rows quarantined: {summary['runs_quarantined']}",
            f"* groups (kept together in the split): {summary['runs_accepted']}"
            f" ({rows.min()}-{rows.max()} rows each)"
            if unit == "groups"
            else "* groups: none (each row is its own group in the split)",
            "",
        ]
    else:
        lines = [
            f"# Ingest report: {dataset}",
            "",
            f"* source: {source}",
            f"* runs accepted: {summary['runs_accepted']}",
            f"* runs quarantined: {summary['runs_quarantined']}",
            f"* rows: {summary['rows']} ({rows.min()}-{rows.max()} per run)",
            f"* height-map layouts read: {summary['layouts']}",
            "",
        ]
    if result.quarantined:
        lines += ["## Quarantined", "", markdown_table(pd.DataFrame(result.quarantined))]
    if result.skipped:
        lines += ["", "## Skipped (folder entries that are not run files)", ""]
        lines += [markdown_table(pd.DataFrame(result.skipped))]
    return summary, "\n".join(lines) + "\n"
