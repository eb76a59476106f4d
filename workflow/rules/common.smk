# Config validation, wildcard lists and every input function; rules never compute paths inline.

import re

from wheelgp.config import (
    DATASET_SOURCES,
    ConfigError,
    method_settings,
    validate_config,
)
from wheelgp.ingest import discover_runs
from wheelgp.split import SPLITS

try:
    validate_config(config)
except ConfigError as error:
    raise WorkflowError(str(error)) from None

DATASETS = sorted(config["datasets"])
METHODS = sorted(config["search"]["methods"])
EDA_FIGURES = [
    "density",
    "correlation",
    "target_density",
    "tsne_2d",
    "tsne_3d",
    "scree",
]


wildcard_constraints:
    dataset="|".join(re.escape(d) for d in DATASETS),
    split="|".join(SPLITS),
    method="|".join(re.escape(m) for m in METHODS),


def dataset_config(wildcards):
    return config["datasets"][wildcards.dataset]


def dataset_source(name):
    """simulate | runs | table: which kind of dataset entry ``name`` is."""
    return next(s for s in DATASET_SOURCES if s in config["datasets"][name])


def dataset_label(wildcards):
    return config["datasets"][wildcards.dataset].get("label", wildcards.dataset)


def dataset_target(name):
    entry = config["datasets"][name]
    return entry["table"]["target"] if "table" in entry else config["target"]


def has_height_maps(name):
    return dataset_source(name) != "table"


def raw_input(wildcards):
    """The raw data of a dataset: the simulator's folder, the user's run files, or a table."""
    entry = dataset_config(wildcards)
    source = dataset_source(wildcards.dataset)
    if source == "simulate":
        return {"runs": f"data/simulated/{wildcards.dataset}"}
    if source == "runs":
        files = discover_runs(
            entry["runs"]["folder"],
            entry["runs"]["glob"],
            key=f"datasets.{wildcards.dataset}.runs.folder",
        )
        return {"runs": [str(p) for p in files.values()]}
    return {"table": entry["table"]["path"]}


def rows_per_run(name):
    entry = config["datasets"][name]
    if "simulate" in entry:
        return entry["simulate"]["steps"]
    if "runs" in entry:
        return entry["runs"]["rows_per_run"]
    return None


def model_stage():
    """Where the GP inputs come from: the filtered features or their principal components."""
    return "pca" if config["model"]["inputs"] == "pca" else "split"


def model_inputs(*splits):
    """Named inputs {split: parquet, features: json} for the model-fitting rules."""
    stage = model_stage()
    inputs = {s: f"results/{{dataset}}/{stage}/{s}.parquet" for s in splits}
    inputs["features"] = (
        "results/{dataset}/pca/features.json"
        if stage == "pca"
        else "results/{dataset}/features/features.json"
    )
    return inputs


def eda_figures(name):
    figures = [f"results/{name}/figures/{f}.png" for f in EDA_FIGURES]
    if has_height_maps(name):
        figures.append(f"results/{name}/figures/height_map.png")
    return figures


def benchmark_files():
    """The benchmark: files of every costly job of the study."""
    files = []
    for name in DATASETS:
        if dataset_source(name) == "simulate":
            files.append(f"benchmarks/simulate/{name}.tsv")
        files.append(f"benchmarks/ingest/{name}.tsv")
        files += [f"benchmarks/plot_tsne/{name}_{d}d.tsv" for d in (2, 3)]
        files.append(f"benchmarks/evaluate_peers/{name}.tsv")
        for rule_name in ("search", "evaluate", "learning_curve"):
            files += [f"benchmarks/{rule_name}/{name}/{m}.tsv" for m in METHODS]
    return files


def get_final_output():
    outputs = []
    for name in DATASETS:
        outputs += [
            f"results/{name}/ingest/report.md",
            f"results/{name}/describe/statistics.md",
            f"results/{name}/features/selection.csv",
            f"results/{name}/pca/explained_variance.csv",
        ]
        outputs += [f"results/{name}/pca/{s}.parquet" for s in SPLITS]
        outputs += eda_figures(name)
        outputs += [f"results/tables/{name}/models_{m}.md" for m in METHODS]
        outputs += [
            f"results/tables/{name}/kernels.md",
            f"results/{name}/figures/learning_curves.png",
            f"results/{name}/figures/comparison.png",
        ]
    outputs += ["results/tables/overall.md", "results/tables/benchmarks.md"]
    return outputs
