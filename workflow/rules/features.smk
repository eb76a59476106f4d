# Positional statistics of the whole dataset (descriptive) and the feature selection of one
# split repeat, computed from its training runs only.


rule derive:
    input:
        table=dataset_path("ingest/table.parquet"),
        height_maps=dataset_path("ingest/height_maps.parquet"),
    output:
        table=dataset_path("derive/table.parquet"),
        columns=report(
            dataset_path("derive/columns.csv"),
            caption="../report/derived.rst",
            category="1 Data",
            subcategory="{dataset}",
        ),
    log:
        dataset_log("derive"),
    benchmark:
        dataset_benchmark("derive")
    conda:
        "../envs/wheelgp.yaml"
    params:
        settings=lambda w: derived_settings(w.dataset),
        excluded=lambda w: [
            dataset_target(w.dataset),
            *config["features"]["leak_columns"],
        ],
    script:
        "../scripts/derive.py"


rule describe:
    # The whole dataset described in one job (all rows, nothing decided on them): its
    # positional statistics, the densities and, for run data, the height map.
    input:
        table=dataset_path("ingest/table.parquet"),
        height_maps=dataset_path("ingest/height_maps.parquet"),
    output:
        table=dataset_path("describe/statistics.parquet"),
        csv=dataset_path("describe/statistics.csv"),
        markdown=report(
            dataset_path("describe/statistics.md"),
            caption="../report/statistics.rst",
            category="1 Data",
            subcategory="{dataset}",
        ),
        density_png=report(
            dataset_path("figures/density.png"),
            caption="../report/density.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        density_svg=dataset_path("figures/density.svg"),
        height_map_png=report(
            dataset_path("figures/height_map.png"),
            caption="../report/height_map.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        height_map_svg=dataset_path("figures/height_map.svg"),
    log:
        dataset_log("describe"),
    wildcard_constraints:
        dataset=dataset_regex(HEIGHT_MAP_DATASETS),
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
        sample=config["eda"]["density_sample"],
        seed=config["eda"]["seed"],
    script:
        "../scripts/describe.py"


use rule describe as describe_table with:
    # A table dataset has no height maps: the statistics and the densities.
    input:
        table=dataset_path("ingest/table.parquet"),
    output:
        table=dataset_path("describe/statistics.parquet"),
        csv=dataset_path("describe/statistics.csv"),
        markdown=report(
            dataset_path("describe/statistics.md"),
            caption="../report/statistics.rst",
            category="1 Data",
            subcategory="{dataset}",
        ),
        density_png=report(
            dataset_path("figures/density.png"),
            caption="../report/density.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        density_svg=dataset_path("figures/density.svg"),
    wildcard_constraints:
        dataset=dataset_regex(TABLE_DATASETS),


rule select_features:
    input:
        # The training runs alone: the validation and test runs make no decision.
        train=repeat_path("split/train.parquet"),
    output:
        features=repeat_path("features/features.json"),
        selection=report(
            repeat_path("features/selection.csv"),
            caption="../report/selection.rst",
            category="1 Data",
            subcategory="{dataset}, repeat {repeat}",
        ),
        correlation=repeat_path("features/correlation.parquet"),
    log:
        repeat_log("select_features"),
    benchmark:
        repeat_benchmark("select_features")
    conda:
        "../envs/wheelgp.yaml"
    params:
        target=lambda w: dataset_target(w.dataset),
        settings=selection_settings(),
        alternatives=lambda w: derived_alternatives(w.dataset),
    script:
        "../scripts/select_features.py"
