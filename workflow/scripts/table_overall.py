"""Snakemake script: every method's final model, the basic model and the peers, all datasets.

Expects:
    input.metrics    list of evaluate's metrics Parquet files (every dataset and method)
    input.peers      list of evaluate_peers' metrics Parquet files (every dataset)
    output.parquet, output.csv, output.markdown
    log[0]
"""

import pandas as pd

from wheelgp.logs import log_to
from wheelgp.tables import overall_table, write_table_files

log = log_to(snakemake.log[0], "table_overall")

gp = pd.concat([pd.read_parquet(p) for p in snakemake.input.metrics], ignore_index=True)
peers = pd.concat([pd.read_parquet(p) for p in snakemake.input.peers], ignore_index=True)
table = overall_table(gp, peers)
write_table_files(
    table,
    snakemake.output.parquet,
    snakemake.output.csv,
    snakemake.output.markdown,
    title="Test-set comparison: final GP models, the basic GP and the peers",
)
missed = table[(table["kind"] == "final") & ~table["meets_goal"]]
log.info("%d of %d final models miss the goal", len(missed), int((table["kind"] == "final").sum()))
