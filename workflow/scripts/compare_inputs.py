"""Snakemake script: basic, SE-ARD, best searched GP and HGB on derived vs thesis inputs.

Expects (rule with wildcards ``dataset``, ``repeat``):
    input.train, input.validation, input.test   split Parquet files (every column)
    input.features   JSON {"features": [...], "target": ...} (with the derived inputs)
    input.derived    the derive stage's columns.csv (which columns are derived)
    input.fitted, input.final   every method's evaluate fitted.json and predictions
    input.peers      the peers' test predictions (their SE-ARD and HGB on the derived inputs)
    params.methods, params.settings, params.seed
    output.predictions   Parquet: inputs, model, run_id, step, y, mean, std
    output.metrics       Parquet: the side-by-side metrics with paired intervals
    output.info          JSON: the best method, the derived and the thesis columns
    output.png, output.svg   force_x over time on three test runs, best GP and HGB
    log[0]
"""

import pandas as pd

from wheelgp.evaluate.inputs import (
    best_method,
    compare_inputs,
    inputs_table,
    thesis_columns,
    time_series_runs,
)
from wheelgp.io import read_json, write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.plots.common import save_figure
from wheelgp.plots.evaluation import force_over_time_figure

log = log_to(snakemake.log[0], "compare_inputs")

chosen = read_json(snakemake.input.features)
derived = pd.read_csv(snakemake.input.derived)["column"].dropna().tolist()
thesis = thesis_columns(chosen["features"], derived)
fitted = {
    m: read_json(p) for m, p in zip(snakemake.params.methods, snakemake.input.fitted, strict=True)
}
final = dict(zip(snakemake.params.methods, snakemake.input.final, strict=True))
best = best_method(fitted)
train, validation, test = (
    pd.read_parquet(getattr(snakemake.input, s)) for s in ("train", "validation", "test")
)
predictions = compare_inputs(
    train,
    validation,
    test,
    chosen["features"],
    thesis,
    chosen["target"],
    snakemake.params.settings,
    random_state=snakemake.params.seed,
    peer_predictions=pd.read_parquet(snakemake.input.peers),
    best_predictions=pd.read_parquet(final[best]) if best else None,
)
table = inputs_table(predictions, seed=snakemake.params.seed)
table.insert(0, "dataset", snakemake.wildcards.dataset)
table["features"] = [
    ", ".join(chosen["features"] if i == "derived" else thesis) for i in table["inputs"]
]
table["best_method"] = [best if m == "best_search" else "" for m in table["model"]]
if "derived_better" in table:
    table["derived_better"] = table["derived_better"].fillna("")
write_parquet(predictions, snakemake.output.predictions)
write_parquet(table, snakemake.output.metrics)
write_json({"best_method": best, "derived": derived, "thesis": thesis}, snakemake.output.info)
log.info("best method by validation RMSE: %s\n%s", best, table.to_string(index=False))

derived_rows = predictions[predictions["inputs"] == "derived"]
gp = "best_search" if best else "se_ard"
runs = time_series_runs(derived_rows[derived_rows["model"] == gp])
fig = force_over_time_figure(
    derived_rows,
    runs,
    {gp: f"best searched GP ({best})" if best else "SE-ARD GP", "hgb": "HGB"},
    f"{snakemake.params.label}: {chosen['target']} on test runs (derived inputs)",
    snakemake.params.dt,
)
save_figure(fig, snakemake.output.png, snakemake.output.svg)
