"""Snakemake script: the multi-fidelity table and its two figures, over every pair.

Expects:
    input.per_run    per-run Parquet files of the multifidelity rule, one per pair
    input.costs      simulate cost.json of every simulated dataset in a pair
    params.pairs     [{low, high}]; params.cost_datasets: the datasets of input.costs
    params.cost_per_run, params.n_bootstrap, params.seed, params.labels {dataset: label}
    output.table (Parquet), output.markdown, output.cost (Parquet: timings)
    output.runs_png/svg, output.cost_png/svg
    log[0]
"""

import pandas as pd

from wheelgp.io import read_json, write_parquet, write_text
from wheelgp.logs import log_to
from wheelgp.multifidelity.cost import point_costs, seconds_per_run
from wheelgp.multifidelity.intervals import REFERENCE, curve_table
from wheelgp.multifidelity.report import curve_markdown
from wheelgp.plots.common import save_figure
from wheelgp.plots.multifidelity import curve_figure

log = log_to(snakemake.log[0], "multifidelity_report")
p, out = snakemake.params, snakemake.output

measured = {d: read_json(f) for d, f in zip(p.cost_datasets, snakemake.input.costs, strict=True)}
tables, costs, labels = [], [], {}
for pair, path in zip(p.pairs, snakemake.input.per_run, strict=True):
    name = f"{pair['low']}->{pair['high']}"
    labels[name] = f"{p.labels[pair['low']]} -> {p.labels[pair['high']]}"
    per_run = pd.read_parquet(path)
    table = curve_table(per_run, REFERENCE, p.n_bootstrap, p.seed)
    table.insert(0, "pair", name)
    n_low = per_run.groupby(["model", "n_high_runs"])["n_low_runs"].first().reset_index()
    tables.append(table.merge(n_low, on=["model", "n_high_runs"]))
    low_cost, high_cost = (
        seconds_per_run(d, measured.get(d), p.cost_per_run) for d in (pair["low"], pair["high"])
    )
    cost = point_costs(per_run, low_cost, high_cost)
    cost.insert(0, "pair", name)
    costs.append(cost)
table = pd.concat(tables, ignore_index=True)
cost = pd.concat(costs, ignore_index=True)
write_parquet(table, out.table)
write_parquet(cost, out.cost)
write_text(curve_markdown(table, REFERENCE), out.markdown)
save_figure(curve_figure(table, "n_high_runs", labels), out.runs_png, out.runs_svg)
with_cost = table.merge(cost, on=["pair", "model", "n_high_runs", "n_low_runs"])
save_figure(curve_figure(with_cost, "simulation_seconds", labels), out.cost_png, out.cost_svg)
log.info("\n%s", table.to_string(index=False))
