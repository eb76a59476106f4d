"""Snakemake script: the tables of one dataset and split repeat: each method's basic/found/
final RMSE, MAE and training time (Tables 3.3-3.8) and the kernel every method found
(Tables 3.9/3.10).

Expects (rule with wildcards ``dataset`` and ``repeat``):
    params.methods   the method names, in the order of every per-method list below
    params.label     the dataset's display name
    input.metrics, input.timings, input.fitted   evaluate's outputs, one per method
    input.kernels, input.infos   the search's kernel.json and info.json, one per method
    input.features   JSON {"features": [...], "target": "force_x"}
    output.parquet, output.csv, output.markdown    each method's metrics (reproducible)
    output.times_csv, output.times_markdown        each method's training times (wall clock)
    output.kernels_parquet, output.kernels_csv, output.kernels_markdown   the kernels
    log[0]
"""

import pandas as pd

from wheelgp.io import markdown_table, read_json, write_csv, write_text
from wheelgp.logs import log_to
from wheelgp.tables import kernel_table, method_table, method_timings, write_table_files

log = log_to(snakemake.log[0], "table_dataset")

methods, label = list(snakemake.params.methods), snakemake.params.label
inputs, output = snakemake.input, snakemake.output
per_method = {
    name: list(getattr(files, name))
    for files, names in (
        (inputs, ("metrics", "timings", "fitted", "kernels", "infos")),
        (output, ("parquet", "csv", "markdown", "times_csv", "times_markdown")),
    )
    for name in names
}
for name, paths in per_method.items():
    if len(paths) != len(methods):
        raise ValueError(f"table_dataset: {len(methods)} methods but {len(paths)} {name} files")

for i, method in enumerate(methods):
    title = f"{method} on {label}"
    write_table_files(
        method_table(
            pd.read_parquet(per_method["metrics"][i]),
            read_json(per_method["fitted"][i]).get("structures"),
        ),
        per_method["parquet"][i],
        per_method["csv"][i],
        per_method["markdown"][i],
        title=f"{title}: test set",
    )
    times = method_timings(pd.read_parquet(per_method["timings"][i]))
    write_csv(times, per_method["times_csv"][i])
    write_text(
        f"# {title}: training time (wall clock, changes between runs)\n\n"
        + markdown_table(times, floatfmt=".3g"),
        per_method["times_markdown"][i],
    )

kernels = {m: read_json(p) for m, p in zip(methods, per_method["kernels"], strict=True)}
infos = {m: read_json(p) for m, p in zip(methods, per_method["infos"], strict=True)}
fallbacks = {m: info["fallback"] if info.get("fell_back") else None for m, info in infos.items()}
features = read_json(inputs.features)["features"]
write_table_files(
    kernel_table(kernels, features, fallbacks, transforms=infos),
    output.kernels_parquet,
    output.kernels_csv,
    output.kernels_markdown,
    title=f"Kernels found by the methods for {label}",
)
