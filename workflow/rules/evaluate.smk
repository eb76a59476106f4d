# Evaluation on the test set: the only rules that read it (with pca_scores, which only transforms).


rule evaluate:
    input:
        **model_inputs("train", "validation", "test"),
        kernel="results/{dataset}/search/{method}/kernel.json",
    output:
        metrics="results/{dataset}/evaluate/{method}/metrics.parquet",
        timings="results/{dataset}/evaluate/{method}/timings.parquet",
        fitted="results/{dataset}/evaluate/{method}/fitted.json",
    log:
        "logs/evaluate/{dataset}/{method}.log",
    benchmark:
        "benchmarks/evaluate/{dataset}/{method}.tsv"
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    resources:
        mem_mb=2000,
    params:
        settings=config["evaluate"]["settings"],
        seed=config["evaluate"]["seed"],
    script:
        "../scripts/evaluate.py"


rule evaluate_peers:
    input:
        **model_inputs("train", "validation", "test"),
    output:
        metrics="results/{dataset}/peers/metrics.parquet",
        timings="results/{dataset}/peers/timings.parquet",
        fitted="results/{dataset}/peers/fitted.json",
    log:
        "logs/evaluate_peers/{dataset}.log",
    benchmark:
        "benchmarks/evaluate_peers/{dataset}.tsv"
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    params:
        settings=config["evaluate"]["settings"],
        seed=config["evaluate"]["seed"],
    script:
        "../scripts/evaluate_peers.py"


rule learning_curve:
    input:
        **model_inputs("train", "test"),
        kernel="results/{dataset}/search/{method}/kernel.json",
        fitted="results/{dataset}/evaluate/{method}/fitted.json",
    output:
        curve="results/{dataset}/learning_curve/{method}.parquet",
    log:
        "logs/learning_curve/{dataset}/{method}.log",
    benchmark:
        "benchmarks/learning_curve/{dataset}/{method}.tsv"
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    params:
        settings=config["evaluate"]["settings"],
        seed=config["evaluate"]["seed"],
    script:
        "../scripts/learning_curve.py"


rule plot_learning_curves:
    input:
        curves=expand(
            "results/{{dataset}}/learning_curve/{method}.parquet", method=METHODS
        ),
    output:
        png=report(
            "results/{dataset}/figures/learning_curves.png",
            caption="../report/learning_curves.rst",
            category="4 Evaluation",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/learning_curves.svg",
    log:
        "logs/plot_learning_curves/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
        score="fraction_of_full",
    script:
        "../scripts/plot_learning_curves.py"
