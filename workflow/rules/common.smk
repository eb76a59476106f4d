# Config validation, wildcard lists, path helpers and every input function; rules never
# compute paths inline.

import re
import sys

from wheelgp.config import (
    DATASET_SOURCES,
    dataset_derived_settings,
    dataset_rows_per_run,
    method_settings,
)
from wheelgp.config import dataset_target as config_dataset_target
from wheelgp.errors import WheelgpError
from wheelgp.features.derived import alternative_columns
from wheelgp.ingest import discover_runs
from wheelgp.simulate import batch_count, run_file_name
from wheelgp.split import SPLITS, repeat_seed
from wheelgp.study import check_before_jobs
from wheelgp.threads import one_thread_per_job

# Jobs inherit this environment: one BLAS/OpenMP thread each (wheelgp/threads.py says why).
one_thread_per_job()

# Everything the config (and a look at the raw folders) decides fails here, before any job.
try:
    SOURCE_WARNINGS, SKIPPED_ENTRIES = check_before_jobs(config, workflow.configfiles)
except WheelgpError as error:
    raise WorkflowError(str(error)) from None
for line in SOURCE_WARNINGS:
    # legal but suspect: one line each on the terminal, the study goes on
    print(line, file=sys.stderr)

STUDY = config["study"]
DATASETS = sorted(config["datasets"])
METHODS = sorted(config["search"]["methods"])
REPEATS = [str(r) for r in range(config["split"]["repeats"])]
MULTIFIDELITY_PAIRS = config["multifidelity"]["pairs"]
MULTIFIDELITY_LOW = {pair["high"]: pair["low"] for pair in MULTIFIDELITY_PAIRS}
#: Exploratory figures of the whole dataset (all rows: descriptive, no decision made on them).
DATASET_FIGURES = ["density"]
#: Exploratory figures of one split repeat (they show the training/validation runs).
REPEAT_FIGURES = ["correlation", "target_density", "tsne_2d", "tsne_3d", "scree"]
#: The dimensions of the t-SNE embeddings (figures tsne_<d>d).
TSNE_DIMS = [2, 3]
SIMULATED = [d for d in DATASETS if "simulate" in config["datasets"][d]]
#: Datasets of runs (simulated or the user's), which have height maps, and table datasets.
TABLE_DATASETS = [d for d in DATASETS if "table" in config["datasets"][d]]
HEIGHT_MAP_DATASETS = [d for d in DATASETS if d not in TABLE_DATASETS]


wildcard_constraints:
    dataset="|".join(re.escape(d) for d in DATASETS),
    split="|".join(SPLITS),
    method="|".join(re.escape(m) for m in METHODS),
    repeat="|".join(REPEATS),


def dataset_regex(names):
    """A wildcard constraint matching exactly the dataset names ``names`` (none: nothing)."""
    return "|".join(re.escape(d) for d in names) or "(?!)"


def dataset_config(wildcards):
    return config["datasets"][wildcards.dataset]


def dataset_source(name):
    """simulate | runs | table: which kind of dataset entry ``name`` is."""
    return next(s for s in DATASET_SOURCES if s in config["datasets"][name])


def dataset_label(wildcards):
    return config["datasets"][wildcards.dataset].get("label", wildcards.dataset)


def dataset_target(name):
    return config_dataset_target(config, name)


def has_height_maps(name):
    return dataset_source(name) != "table"


def simulated_run_files(name):
    """The declared run files of simulated dataset ``name`` (their count is in the config)."""
    entry = config["datasets"][name]["simulate"]
    return [
        f"{simulated_dir(name)}/{run_file_name(i, entry['format'])}"
        for i in range(entry["runs"])
    ]


def simulate_params(name):
    entry = config["datasets"][name]["simulate"]
    return {
        "fidelity": entry["fidelity"],
        "n_runs": entry["runs"],
        "seed": entry["seed"],
        "soil_mode": entry["soil_mode"],
        "fmt": entry["format"],
        "n_steps": entry["steps"],
    }


def simulate_threads(name, cores=2):
    """Worker processes of a simulate job: its batches, at most ``cores`` (one batch runs
    on one, and a job holding a second core it cannot use keeps the other jobs off it).
    """
    entry = config["datasets"][name]["simulate"]
    return min(cores, batch_count(entry["fidelity"], entry["runs"]))


def raw_input(wildcards):
    """The raw data of a dataset: the simulator's folder, the user's run files, or a table."""
    entry = dataset_config(wildcards)
    source = dataset_source(wildcards.dataset)
    if source == "simulate":
        return {"runs": simulated_run_files(wildcards.dataset)}
    if source == "runs":
        files = discover_runs(
            entry["runs"]["folder"],
            entry["runs"]["glob"],
            key=f"datasets.{wildcards.dataset}.runs.folder",
        )
        return {"runs": [str(p) for p in files.values()]}
    return {"table": entry["table"]["path"]}


def resampled_unit(name):
    """What a run is in dataset ``name``: ``run``, or a table's ``group`` or ``row``."""
    entry = config["datasets"][name]
    if "table" not in entry:
        return "run"
    return "group" if entry["table"]["group"] else "row"


def rows_per_run(name):
    return dataset_rows_per_run(config, name)


def derived_settings(name):
    """``features.derived`` with the dataset's own ``derived`` block on top, resolved."""
    return dataset_derived_settings(config, name)


def derived_alternatives(name):
    """Groups of derived columns of which the feature filter keeps one (run-wise CV on training)."""
    return alternative_columns(derived_settings(name))


def evaluate_settings(method=None):
    """The evaluation settings of one method's models (or of the peers, ``method`` None):
    the methods of ``evaluate.white_noise_methods`` keep the thesis's white-noise models.
    """
    settings = dict(config["evaluate"]["settings"])
    if method in config["evaluate"]["white_noise_methods"]:
        settings["noise"] = "white"
    return settings


def compare_inputs():
    """Whether the study refits a few models on the thesis's inputs beside the derived ones."""
    return config["evaluate"]["compare_inputs"] and any(
        derived_settings(name)["enabled"] for name in DATASETS
    )


def selection_settings():
    """The ``features`` settings of the filter (the derived inputs are the derive rule's)."""
    return {k: v for k, v in config["features"].items() if k != "derived"}


# --- paths ------------------------------------------------------------------------------------
# Every study has its own folder (wheelgp/study.py), results/<study>/:
#   <dataset>/{ingest,derive,describe,figures,simulate}/...        before the split
#   <dataset>/repeat_<r>/{split,features,pca,search/<m>,evaluate/<m>,peers,
#                         learning_curve,figures}/...              one split repeat
#   tables/repeat_<r>/overall.*, tables/repeat_<r>/<dataset>/{models_<m>,kernels}.*, tables/*
#   multifidelity/repeat_<r>/..., report.html
#   logs/<rule>/<dataset>[/repeat_<r>][/<name>].log, benchmarks/<rule>/... .tsv alike
# and its simulated runs go to data/simulated/<study>/<dataset>/. Rules build every path with
# these helpers; called with the defaults they give wildcard patterns, with dataset=/repeat=
# values they give concrete files (rule all, aggregates).


def study_path(path):
    """``results/<study>/<path>``: anything the study writes."""
    return f"results/{STUDY}/{path}"


def simulated_dir(name):
    """``data/simulated/<study>/<dataset>``: the simulated runs of one dataset."""
    return f"data/simulated/{STUDY}/{name}"


def dataset_path(path, dataset="{dataset}"):
    """``results/<study>/<dataset>/<path>``: a result of the whole dataset (before the split)."""
    return study_path(f"{dataset}/{path}")


def table_path(path):
    """``results/<study>/tables/<path>``: a table across repeats (summary, benchmarks)."""
    return study_path(f"tables/{path}")


def report_path():
    """``results/<study>/report.html``: where ``snakemake --report`` writes the study's page."""
    return study_path("report.html")


def repeat_dir(repeat="{repeat}"):
    """The folder name of one split repeat: ``repeat_<r>``."""
    return f"repeat_{repeat}"


def repeat_path(path, dataset="{dataset}", repeat="{repeat}"):
    """``results/<study>/<dataset>/repeat_<r>/<path>``: one dataset and split repeat."""
    return dataset_path(f"{repeat_dir(repeat)}/{path}", dataset)


def repeat_table(path, repeat="{repeat}"):
    """``results/<study>/tables/repeat_<r>/<path>``: a table of one repeat."""
    return table_path(f"{repeat_dir(repeat)}/{path}")


def repeat_table_links(path):
    """Each repeat's ``path`` relative to the study's ``tables/`` (links from the summary)."""
    return [f"{repeat_dir(r)}/{path}" for r in REPEATS]


def _job_file(root, suffix, rule_name, name, dataset, repeat):
    parts = [study_path(root), rule_name, dataset, repeat and repeat_dir(repeat), name]
    return "/".join(p for p in parts if p) + suffix


def repeat_log(rule_name, name=None, dataset="{dataset}", repeat="{repeat}"):
    """``results/<study>/logs/<rule>/<dataset>/repeat_<r>[/<name>].log``.

    ``dataset=None``: a job across datasets; ``repeat=None``: a job before the split.
    """
    return _job_file("logs", ".log", rule_name, name, dataset, repeat)


def repeat_benchmark(rule_name, name=None, dataset="{dataset}", repeat="{repeat}"):
    """``results/<study>/benchmarks/<rule>/<dataset>/repeat_<r>[/<name>].tsv``, as the log."""
    return _job_file("benchmarks", ".tsv", rule_name, name, dataset, repeat)


def dataset_log(rule_name, dataset="{dataset}"):
    """``results/<study>/logs/<rule>/<dataset>.log``: a job of the whole dataset."""
    return repeat_log(rule_name, None, dataset, None)


def dataset_benchmark(rule_name, dataset="{dataset}"):
    """``results/<study>/benchmarks/<rule>/<dataset>.tsv``: a job of the whole dataset."""
    return repeat_benchmark(rule_name, None, dataset, None)


def study_log(rule_name):
    """``results/<study>/logs/<rule>.log``: a job of the whole study."""
    return repeat_log(rule_name, None, None, None)


def study_benchmark(rule_name):
    """``results/<study>/benchmarks/<rule>.tsv``: a job of the whole study."""
    return repeat_benchmark(rule_name, None, None, None)


def per_method(pattern):
    """``pattern`` for every configured method, other wildcards left in place."""
    return expand(pattern, method=METHODS, allow_missing=True)


def per_repeat(pattern):
    """``pattern`` for every configured split repeat, other wildcards left in place."""
    return expand(pattern, repeat=REPEATS, allow_missing=True)


def dataset_repeats():
    """Every ``(dataset, repeat)`` pair, repeats outer: the order of per-dataset table lists."""
    return [(d, r) for r in REPEATS for d in DATASETS]


def per_dataset_repeat(path):
    """``results/tables/repeat_<r>/<dataset>/<path>`` for every pair of :func:`dataset_repeats`."""
    return [repeat_table(f"{d}/{path}", r) for d, r in dataset_repeats()]


def split_table(wildcards):
    """The one table the split divides into runs: every candidate column, every row.

    That is the derive table: the ingest columns and the derived inputs (``features.derived``).
    """
    return dataset_path("derive/table.parquet", wildcards.dataset)


def split_seed(wildcards):
    """The permutation seed of a repeat: ``split.seed`` for repeat 0, derived from it after."""
    return repeat_seed(config["split"]["seed"], int(wildcards.repeat))


def model_stage():
    """Where the GP inputs come from: the filtered features or their principal components."""
    return "pca" if config["model"]["inputs"] == "pca" else "split"


def model_inputs(*splits):
    """Named inputs {split: parquet, features: json} of one repeat, for the model-fitting rules."""
    stage = model_stage()
    inputs = {s: repeat_path(f"{stage}/{s}.parquet") for s in splits}
    inputs["features"] = repeat_path(
        "pca/features.json" if stage == "pca" else "features/features.json"
    )
    return inputs


def dataset_figures(name):
    figures = [dataset_path(f"figures/{f}.png", name) for f in DATASET_FIGURES]
    if has_height_maps(name):
        figures.append(dataset_path("figures/height_map.png", name))
    return figures


def benchmark_files():
    """The benchmark: files of every costly job of the study (the jobs rule all asks for)."""
    files = []
    for name in DATASETS:
        if dataset_source(name) == "simulate":
            files.append(dataset_benchmark("simulate", name))
        files.append(dataset_benchmark("ingest", name))
        files.append(dataset_benchmark("derive", name))
        first = REPEATS[0]
        files.append(repeat_benchmark("plot_tsne", None, name, first))
        files.append(repeat_benchmark("learning_curve", None, name, first))
        if name in MULTIFIDELITY_LOW:
            files.append(repeat_benchmark("multifidelity", None, name, first))
        if compare_inputs():
            files.append(repeat_benchmark("compare_inputs", None, name, first))
        for r in REPEATS:
            files.append(repeat_benchmark("evaluate_peers", None, name, r))
            for rule_name in ("search", "evaluate"):
                files += [repeat_benchmark(rule_name, m, name, r) for m in METHODS]
        files.append(dataset_benchmark("surrogate", name))
    files.append(study_benchmark("table_overall"))
    return files


def multifidelity_kernel_methods():
    """The search methods whose kernels the multi-fidelity stage chooses from."""
    kernel = config["multifidelity"]["kernel"]
    return METHODS if kernel == "best" else [kernel]


def multifidelity_inputs(wildcards):
    """Named inputs of one pair and repeat: both fidelities' splits, features and kernels."""
    high, low = wildcards.dataset, MULTIFIDELITY_LOW[wildcards.dataset]
    r = wildcards.repeat
    inputs = {}
    for prefix, name, splits in (
        ("high", high, ("train", "validation", "test")),
        ("low", low, ("train",)),
    ):
        for s in splits:
            inputs[f"{prefix}_{s}"] = repeat_path(f"split/{s}.parquet", name, r)
        inputs[f"{prefix}_assignment"] = repeat_path(
            "split/assignment.parquet", name, r
        )
        inputs[f"{prefix}_features"] = repeat_path("features/features.json", name, r)
        methods = multifidelity_kernel_methods()
        inputs[f"{prefix}_kernels"] = [
            repeat_path(f"search/{m}/kernel.json", name, r) for m in methods
        ]
        inputs[f"{prefix}_infos"] = [
            repeat_path(f"search/{m}/info.json", name, r) for m in methods
        ]
    return inputs


def multifidelity_cost_datasets():
    """The simulated datasets of the pairs whose measured cost.json is needed."""
    names = {n for pair in MULTIFIDELITY_PAIRS for n in (pair["low"], pair["high"])}
    given = config["multifidelity"]["cost_per_run"]
    return sorted(
        n for n in names if dataset_source(n) == "simulate" and n not in given
    )


def multifidelity_figure(name, repeat="{repeat}"):
    """``results/<study>/multifidelity/repeat_<r>/<name>``: a cross-pair output of one repeat."""
    return study_path(f"multifidelity/{repeat_dir(repeat)}/{name}")


def multifidelity_report_inputs(wildcards):
    return {
        "per_run": [
            repeat_path("multifidelity/per_run.parquet", pair["high"], wildcards.repeat)
            for pair in MULTIFIDELITY_PAIRS
        ],
        "costs": [
            dataset_path("simulate/cost.json", n) for n in multifidelity_cost_datasets()
        ],
    }


def get_final_output():
    """Every dataset's raw runs and front half; every repeat's tables; the figures of repeat 0.

    The exploratory figures of the split and the learning curves (costly, and the thesis's
    figures show one split) are drawn for repeat 0 only; ask for another repeat's by path.
    """
    outputs = []
    for name in DATASETS:
        if dataset_source(name) == "simulate":
            # Asked for here, not only as ingest's inputs: Snakemake does not rerun a job whose
            # outputs are up to date for a missing input, so a deleted run would stay deleted.
            outputs += simulated_run_files(name)
        outputs += [
            dataset_path("ingest/report.md", name),
            dataset_path("describe/statistics.md", name),
            dataset_path("derive/columns.csv", name),
        ]
        outputs += dataset_figures(name)
        outputs.append(surrogate_path("card.md", name))
        first = REPEATS[0]
        outputs += [repeat_path(f"pca/{s}.parquet", name, first) for s in SPLITS]
        outputs.append(repeat_path("pca/explained_variance.csv", name, first))
        outputs += [
            repeat_path(f"figures/{f}.png", name, first) for f in REPEAT_FIGURES
        ]
        outputs.append(repeat_path("figures/learning_curves.png", name, first))
        for r in REPEATS:
            outputs.append(repeat_path("features/selection.csv", name, r))
            outputs += [repeat_table(f"{name}/models_{m}.md", r) for m in METHODS]
            outputs.append(repeat_table(f"{name}/kernels.md", r))
            outputs.append(repeat_path("figures/comparison.png", name, r))
            outputs.append(repeat_path("figures/calibration.png", name, r))
            outputs.append(repeat_table(f"{name}/runs.md", r))
        if compare_inputs():
            outputs.append(repeat_path("figures/force_over_time.png", name, first))
    if compare_inputs():
        outputs.append(repeat_table("inputs.md", REPEATS[0]))
    outputs += [repeat_table("overall.md", r) for r in REPEATS]
    outputs += [table_path("overall.md"), table_path("benchmarks.md")]
    if MULTIFIDELITY_PAIRS:
        # repeat 0 only: the curve refits every model at every size and seed
        outputs += [
            repeat_table("multifidelity.md", REPEATS[0]),
            multifidelity_figure("figures/runs.png", REPEATS[0]),
            multifidelity_figure("figures/cost.png", REPEATS[0]),
        ]
    return outputs


# --- the surrogate ----------------------------------------------------------------------------
#: The split repeat whose models the surrogate deploys.
SURROGATE_REPEAT = REPEATS[0]


def surrogate_path(path, dataset="{dataset}"):
    """``results/<study>/<dataset>/surrogate/<path>``: the deployable surrogate of a dataset."""
    return dataset_path(f"surrogate/{path}", dataset)


def surrogate_inputs(wildcards):
    """Every candidate's posterior, the model inputs and the raw test rows of repeat 0."""
    name, r = wildcards.dataset, SURROGATE_REPEAT
    stage = model_stage()
    inputs = {
        "train": repeat_path("split/train.parquet", name, r),
        "test": repeat_path("split/test.parquet", name, r),
        "validation": repeat_path(f"{stage}/validation.parquet", name, r),
        "features": repeat_path("features/features.json", name, r),
        "derived": dataset_path("derive/columns.csv", name),
        "posteriors": [
            repeat_path(f"evaluate/{m}/posterior.json", name, r) for m in METHODS
        ]
        + [repeat_path("peers/posterior.json", name, r)],
        "arrays": [repeat_path(f"evaluate/{m}/posterior.npz", name, r) for m in METHODS]
        + [repeat_path("peers/posterior.npz", name, r)],
        "predictions": [
            repeat_path(f"evaluate/{m}/predictions.parquet", name, r) for m in METHODS
        ]
        + [repeat_path("peers/predictions.parquet", name, r)],
    }
    if stage == "pca":
        inputs["pca"] = repeat_path("pca/model.json", name, r)
    if dataset_source(name) == "simulate":
        inputs["cost"] = dataset_path("simulate/cost.json", name)
    return inputs


def own_config(name):
    """The config as one dataset's results see it: its own entry and the shared sections."""
    shared = {k: v for k, v in config.items() if k not in ("datasets", "multifidelity")}
    return {**shared, "dataset": config["datasets"][name]}


def surrogate_params(wildcards):
    """What the surrogate script needs from the config (candidates in input order)."""
    import hashlib
    import json

    name = wildcards.dataset
    return {
        "candidates": [*METHODS, "se_ard"],
        "model": config["surrogate"]["model"],
        "target": dataset_target(name),
        "derive": derived_settings(name),
        "excluded": [dataset_target(name), *config["features"]["leak_columns"]],
        "evaluate_settings": config["evaluate"]["settings"],
        "intervals": config["evaluate"]["intervals"],
        "repeat": int(SURROGATE_REPEAT),
        "unit": resampled_unit(name),
        # this dataset's entry and the shared sections: another dataset's change keeps it
        "config_hash": hashlib.sha256(
            json.dumps(own_config(name), sort_keys=True, default=str).encode()
        ).hexdigest(),
    }
