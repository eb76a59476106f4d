rule split:
    input:
        table="results/{dataset}/ingest/table.parquet",
        features="results/{dataset}/features/features.json",
    output:
        assignment="results/{dataset}/split/assignment.parquet",
        train="results/{dataset}/split/train.parquet",
        validation="results/{dataset}/split/validation.parquet",
        test="results/{dataset}/split/test.parquet",
        summary="results/{dataset}/split/summary.json",
    log:
        "logs/split/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        fractions={s: config["split"][s] for s in SPLITS},
        seed=config["split"]["seed"],
    script:
        "../scripts/split.py"
