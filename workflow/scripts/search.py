"""Snakemake script: run one kernel-search method on the training and validation splits."""

import pandas as pd

from wheelgp.io import read_json, write_json, write_parquet
from wheelgp.logs import log_to, notice
from wheelgp.search import kernel_record, search

log = log_to(snakemake.log[0], "search")

chosen = read_json(snakemake.input.features)
features, target = chosen["features"], chosen["target"]
train = pd.read_parquet(snakemake.input.train)
validation = pd.read_parquet(snakemake.input.validation)
settings = dict(snakemake.params.settings)
if "n_jobs" in settings:
    settings["n_jobs"] = min(settings["n_jobs"], snakemake.threads)
result = search(
    snakemake.params.algorithm,
    train[features].to_numpy(float),
    train[target].to_numpy(float),
    validation[features].to_numpy(float),
    validation[target].to_numpy(float),
    settings=settings,
    random_state=snakemake.params.seed,
    log=log.info,
    groups_val=validation["run_id"].to_numpy(),
)
# the chosen kernel with its jitter, input transform and (compositional) path: evaluation
# starts there
write_json(kernel_record(result), snakemake.output.kernel)
write_parquet(result.trace, snakemake.output.trace)
info = dict(result.info)
# Wall time is in the benchmark file; keeping it out of info.json keeps reruns identical.
seconds = info.pop("wall_seconds", None)
info.update(features=features, target=target, expression=str(result.kernel))
write_json(info, snakemake.output.info)
log.info("chosen kernel: %s (%.1f s)", result.kernel, seconds or float("nan"))
if info["fell_back"]:
    notice(
        log,
        f"search: datasets.{snakemake.wildcards.dataset} {snakemake.wildcards.method}"
        f" fell back: {info['fallback']}",
    )
