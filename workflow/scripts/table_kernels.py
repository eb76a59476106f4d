"""Snakemake script: the kernels found by every method for one dataset (Tables 3.9/3.10).

Expects (rule with wildcard ``dataset``):
    input.kernels    list of the search's kernel.json files, one per method
    input.infos      the search's info.json files, same order (fallbacks, input transforms)
    input.features   JSON {"features": [...], "target": "force_x"}
    params.methods   list of method names, in the order of input.kernels
    params.label     the dataset's display name
    output.parquet, output.csv, output.markdown
    log[0]
"""

from wheelgp.io import read_json
from wheelgp.logs import log_to
from wheelgp.tables import kernel_table, write_table_files

log = log_to(snakemake.log[0], "table_kernels")

methods = list(snakemake.params.methods)
paths = list(snakemake.input.kernels)
if len(methods) != len(paths):
    raise ValueError(f"table_kernels: {len(methods)} methods but {len(paths)} kernel files")
kernels = {m: read_json(p) for m, p in zip(methods, paths, strict=True)}
infos = {m: read_json(p) for m, p in zip(methods, snakemake.input.infos, strict=True)}
fallbacks = {m: info["fallback"] if info.get("fell_back") else None for m, info in infos.items()}
features = read_json(snakemake.input.features)["features"]
write_table_files(
    kernel_table(kernels, features, fallbacks, transforms=infos),
    snakemake.output.parquet,
    snakemake.output.csv,
    snakemake.output.markdown,
    title=f"Kernels found by the methods for {snakemake.params.label}",
)
