# Split by run, once per repeat, before any decision is made on the data: every candidate
# column goes into each set, and feature selection, PCA, search and tuning read the sets.


rule split:
    input:
        table=split_table,
    output:
        assignment=repeat_path("split/assignment.parquet"),
        train=repeat_path("split/train.parquet"),
        validation=repeat_path("split/validation.parquet"),
        test=repeat_path("split/test.parquet"),
        summary=repeat_path("split/summary.json"),
    log:
        repeat_log("split"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        fractions={s: config["split"][s] for s in SPLITS},
        seed=split_seed,
    script:
        "../scripts/split.py"
