"""Snakemake script: the multi-fidelity curve of one high-fidelity dataset and its low fidelity.

Expects (rule with wildcard ``dataset`` = the high fidelity):
    input.high_{train,validation,test}, input.low_train   split Parquet files
    input.high_assignment, input.low_assignment           run_id -> split (all run ids)
    input.high_features, input.low_features               {"features": [...], "target": ...}
    input.high_kernels, input.low_kernels                 search kernel.json, one per method
    input.high_infos, input.low_infos                     search info.json, same order
    params.low       the low-fidelity dataset's name
    params.methods   the methods of those kernel lists, in order
    params.settings  config["multifidelity"] (models, high_runs, seeds, ...)
    params.evaluation  config["evaluate"]["settings"] (the tree peers' tuning)
    output.per_run, output.rho, output.timings   Parquet; output.fitted JSON
    log[0]
"""

import pandas as pd

from wheelgp.io import read_json, write_json, write_parquet
from wheelgp.logs import log_to
from wheelgp.multifidelity.study import (
    DEFAULT_CURVE_SETTINGS,
    Fidelity,
    choose_kernel_method,
    multifidelity_curve,
)

log = log_to(snakemake.log[0], "multifidelity")
inp, p = snakemake.input, snakemake.params


def fidelity(prefix, name, splits):
    chosen = read_json(inp[f"{prefix}_features"])
    infos = {m: read_json(f) for m, f in zip(p.methods, inp[f"{prefix}_infos"], strict=True)}
    method = choose_kernel_method({m: i.get("chosen_val_rmse") for m, i in infos.items()})
    kernel = read_json(inp[f"{prefix}_kernels"][p.methods.index(method)])
    log.info("%s: kernel of %s: %s", name, method, kernel["expression"])
    tables = {s: pd.read_parquet(inp[f"{prefix}_{s}"]) for s in splits}
    runs = pd.read_parquet(inp[f"{prefix}_assignment"])["run_id"].tolist()
    fid = Fidelity(name, tables["train"], chosen["features"], chosen["target"], kernel, runs)
    fid.validation, fid.test = tables.get("validation"), tables.get("test")
    return fid, method


low, low_method = fidelity("low", p.low, ["train"])
high, high_method = fidelity("high", snakemake.wildcards.dataset, ["train", "validation", "test"])
settings = {k: v for k, v in p.settings.items() if k in DEFAULT_CURVE_SETTINGS and k != "seed"}
per_run, rho, timings, fitted = multifidelity_curve(
    low, high, settings, p.settings["seed"], log=log.info, evaluation=p.evaluation
)
fitted["kernel_methods"] = {"low": low_method, "high": high_method}
for frame in (per_run, rho, timings):
    frame.insert(0, "pair", f"{p.low}->{snakemake.wildcards.dataset}")
write_parquet(per_run, snakemake.output.per_run)
write_parquet(rho, snakemake.output.rho)
write_parquet(timings, snakemake.output.timings)
write_json(fitted, snakemake.output.fitted)
