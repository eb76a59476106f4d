rule ingest:
    input:
        unpack(raw_input),
    output:
        table="results/{dataset}/ingest/table.parquet",
        height_maps="results/{dataset}/ingest/height_maps.parquet",
        report=report(
            "results/{dataset}/ingest/report.md",
            caption="../report/ingest.rst",
            category="1 Data",
            subcategory="{dataset}",
        ),
        summary="results/{dataset}/ingest/report.json",
    log:
        "logs/ingest/{dataset}.log",
    benchmark:
        "benchmarks/ingest/{dataset}.tsv"
    conda:
        "../envs/wheelgp.yaml"
    params:
        source=lambda w: dataset_source(w.dataset),
        entry=dataset_config,
        rows_per_run=lambda w: rows_per_run(w.dataset),
        on_error=config["ingest"]["on_error"],
        bounds=config["ingest"]["bounds"],
    script:
        "../scripts/ingest.py"
