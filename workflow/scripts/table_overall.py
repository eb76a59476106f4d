"""Snakemake script: the overall comparison of every split repeat, and its summary over repeats.

Per repeat: every method's final model, the basic model and the peers on that repeat's test
runs, all datasets. Then the mean and spread of each row over the repeats, on a page that links
the per-repeat tables.

Expects:
    input.metrics    evaluate's metrics Parquet files (every dataset, method and repeat)
    input.peers      evaluate_peers' metrics Parquet files (every dataset and repeat)
    params.repeats   the repeat numbers, in the order of the per-repeat outputs
    params.links     each repeat's overall.md relative to the summary page
    output.parquet, output.csv, output.markdown   lists, one file per repeat
    output.summary_parquet, output.summary_csv, output.summary_markdown
    log[0]
"""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.tables import overall_table, repeats_summary, write_table_files

log = log_to(snakemake.log[0], "table_overall")

repeats = list(snakemake.params.repeats)
gp = pd.concat([pd.read_parquet(p) for p in snakemake.input.metrics], ignore_index=True)
peers = pd.concat([pd.read_parquet(p) for p in snakemake.input.peers], ignore_index=True)
tables = {}
for i, repeat in enumerate(repeats):
    table = overall_table(gp[gp["repeat"] == repeat], peers[peers["repeat"] == repeat])
    write_table_files(
        table,
        snakemake.output.parquet[i],
        snakemake.output.csv[i],
        snakemake.output.markdown[i],
        title=(
            "Test-set comparison: final GP models, the basic GP and the peers"
            f" (split repeat {repeat})"
        ),
    )
    missed = table[(table["kind"] == "final") & ~table["meets_goal"]]
    finals = int((table["kind"] == "final").sum())
    log.info("repeat %d: %d of %d final models miss the goal", repeat, len(missed), finals)
    tables[repeat] = table

links = ", ".join(
    f"[repeat {r}]({link})" for r, link in zip(repeats, snakemake.params.links, strict=True)
)
write_table_files(
    repeats_summary(tables),
    snakemake.output.summary_parquet,
    snakemake.output.summary_csv,
    snakemake.output.summary_markdown,
    title="Test-set comparison over split repeats: mean and spread",
    footer=(
        f"Mean and sample standard deviation over {len(repeats)} seeded split(s) by run"
        " (nan with one split); `meets_goal_repeats`: in how many splits the row"
        " met the goal. The spread shows how much the choice of test runs alone moves a number;"
        " a model beats another only where the by-run bootstrap interval of their difference"
        f" excludes zero. Per-repeat tables: {links}."
    ),
)
