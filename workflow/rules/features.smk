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
    log:
        dataset_log("describe"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/describe.py"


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
