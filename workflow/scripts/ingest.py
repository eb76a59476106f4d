"""Snakemake script: validate raw runs (or a table) into tidy Parquet and an ingest report."""

from pathlib import Path

from wheelgp.contract import RUN_ID, STEP
from wheelgp.ingest import ingest_report, ingest_runs, ingest_table, quarantine_summary
from wheelgp.ingest.runs import check_target_varies
from wheelgp.io import write_json, write_parquet, write_text
from wheelgp.logs import log_to, notice

log = log_to(snakemake.log[0], "ingest")


params = snakemake.params
dataset = snakemake.wildcards.dataset
if params.source == "table":
    entry = params.entry["table"]
    result = ingest_table(
        entry["path"],
        entry["target"],
        entry["group"],
        on_error=params.on_error,
        key=f"datasets.{dataset}.table",
    )
    write_parquet(result.table.iloc[:0][[RUN_ID, STEP]], snakemake.output.height_maps)
else:
    runs = {Path(p).stem: Path(p) for p in snakemake.input.runs}
    result = ingest_runs(
        runs,
        snakemake.output.height_maps,
        params.rows_per_run,
        params.on_error,
        log=log.info,
        bounds=params.bounds,
    )

result.skipped = list(params.skipped)
for line in [
    *result.warnings,
    *(f"ingest: {s['file']}: {s['reason']}; skipped" for s in result.skipped),
]:
    notice(log, line)
check_target_varies(result.table, params.target, f"datasets.{dataset}")
write_parquet(result.table, snakemake.output.table, sort_by=[RUN_ID, STEP])
summary, markdown = ingest_report(dataset, params.source, result)
write_json(summary, snakemake.output.summary)
write_text(markdown, snakemake.output.report)
log.info("%d runs accepted, %d quarantined", len(result.accepted), len(result.quarantined))
if result.quarantined:
    notice(log, quarantine_summary(dataset, result, snakemake.output.report))
