# Kernel search per (dataset, repeat, method): reads the training and validation splits only.


rule search:
    input:
        **model_inputs("train", "validation"),
    output:
        kernel=repeat_path("search/{method}/kernel.json"),
        trace=repeat_path("search/{method}/trace.parquet"),
        info=repeat_path("search/{method}/info.json"),
    log:
        repeat_log("search", "{method}"),
    benchmark:
        repeat_benchmark("search", "{method}")
    # The longest jobs of a study start first (a ready search before any other ready job),
    # so that none of them is left to run alone at the end.
    priority: 1
    conda:
        "../envs/wheelgp.yaml"
    threads: lambda w: method_settings(config, w.method)[1].get("n_jobs", 1)
    resources:
        mem_mb=4000,
    params:
        algorithm=lambda w: method_settings(config, w.method)[0],
        settings=lambda w: method_settings(config, w.method)[1],
        seed=config["search"]["seed"],
    script:
        "../scripts/search.py"
