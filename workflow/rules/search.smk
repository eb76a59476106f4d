# Kernel search per (dataset, method): reads the training and validation splits only.


rule search:
    input:
        **model_inputs("train", "validation"),
    output:
        kernel="results/{dataset}/search/{method}/kernel.json",
        trace="results/{dataset}/search/{method}/trace.parquet",
        info="results/{dataset}/search/{method}/info.json",
    log:
        "logs/search/{dataset}/{method}.log",
    benchmark:
        "benchmarks/search/{dataset}/{method}.tsv"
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
