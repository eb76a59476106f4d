rule ingest:
    input:
        unpack(raw_input),
    output:
        table=dataset_path("ingest/table.parquet"),
        height_maps=dataset_path("ingest/height_maps.parquet"),
        report=report(
            dataset_path("ingest/report.md"),
            caption="../report/ingest.rst",
            category="1 Data",
            subcategory="{dataset}",
        ),
        summary=dataset_path("ingest/report.json"),
    log:
        dataset_log("ingest"),
    benchmark:
        dataset_benchmark("ingest")
    conda:
        "../envs/wheelgp.yaml"
    params:
        source=lambda w: dataset_source(w.dataset),
        entry=dataset_config,
        rows_per_run=lambda w: rows_per_run(w.dataset),
        on_error=config["ingest"]["on_error"],
        bounds=config["ingest"]["bounds"],
        target=lambda w: dataset_target(w.dataset),
        skipped=lambda w: SKIPPED_ENTRIES.get(w.dataset, []),
    script:
        "../scripts/ingest.py"
