# The thesis's result tables (3.3-3.10), the overall comparison and where the time goes.


rule table_method:
    input:
        metrics="results/{dataset}/evaluate/{method}/metrics.parquet",
        timings="results/{dataset}/evaluate/{method}/timings.parquet",
    output:
        parquet="results/tables/{dataset}/models_{method}.parquet",
        csv="results/tables/{dataset}/models_{method}.csv",
        markdown=report(
            "results/tables/{dataset}/models_{method}.md",
            caption="../report/table_method.rst",
            category="4 Evaluation",
            subcategory="{dataset}",
        ),
    log:
        "logs/table_method/{dataset}/{method}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/table_method.py"


rule table_kernels:
    input:
        kernels=expand(
            "results/{{dataset}}/search/{method}/kernel.json", method=METHODS
        ),
        features=model_inputs()["features"],
    output:
        parquet="results/tables/{dataset}/kernels.parquet",
        csv="results/tables/{dataset}/kernels.csv",
        markdown=report(
            "results/tables/{dataset}/kernels.md",
            caption="../report/table_kernels.rst",
            category="3 Kernel search",
            subcategory="{dataset}",
        ),
    log:
        "logs/table_kernels/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        methods=METHODS,
        label=dataset_label,
    script:
        "../scripts/table_kernels.py"


rule table_overall:
    input:
        metrics=expand(
            "results/{dataset}/evaluate/{method}/metrics.parquet",
            dataset=DATASETS,
            method=METHODS,
        ),
        peers=expand("results/{dataset}/peers/metrics.parquet", dataset=DATASETS),
    output:
        parquet="results/tables/overall.parquet",
        csv="results/tables/overall.csv",
        markdown=report(
            "results/tables/overall.md",
            caption="../report/table_overall.rst",
            category="4 Evaluation",
        ),
    log:
        "logs/table_overall.log",
    conda:
        "../envs/wheelgp.yaml"
    script:
        "../scripts/table_overall.py"


rule plot_comparison:
    input:
        overall="results/tables/overall.parquet",
    output:
        png=report(
            "results/{dataset}/figures/comparison.png",
            caption="../report/comparison.rst",
            category="4 Evaluation",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/comparison.svg",
    log:
        "logs/plot_comparison/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/plot_comparison.py"


rule benchmark_table:
    input:
        benchmarks=benchmark_files(),
    output:
        parquet="results/tables/benchmarks.parquet",
        csv="results/tables/benchmarks.csv",
        markdown=report(
            "results/tables/benchmarks.md",
            caption="../report/benchmarks.rst",
            category="5 Where the time goes",
        ),
    log:
        "logs/benchmark_table.log",
    conda:
        "../envs/wheelgp.yaml"
    script:
        "../scripts/benchmark_table.py"
