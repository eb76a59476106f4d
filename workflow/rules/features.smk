rule describe:
    input:
        table="results/{dataset}/ingest/table.parquet",
    output:
        table="results/{dataset}/describe/statistics.parquet",
        csv="results/{dataset}/describe/statistics.csv",
        markdown=report(
            "results/{dataset}/describe/statistics.md",
            caption="../report/statistics.rst",
            category="1 Data",
            subcategory="{dataset}",
        ),
    log:
        "logs/describe/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/describe.py"


rule select_features:
    input:
        table="results/{dataset}/ingest/table.parquet",
    output:
        features="results/{dataset}/features/features.json",
        selection=report(
            "results/{dataset}/features/selection.csv",
            caption="../report/selection.rst",
            category="1 Data",
            subcategory="{dataset}",
        ),
        correlation="results/{dataset}/features/correlation.parquet",
    log:
        "logs/select_features/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        target=lambda w: dataset_target(w.dataset),
        settings=config["features"],
    script:
        "../scripts/select_features.py"
