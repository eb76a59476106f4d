# Exploratory figures (thesis section 3.4), one rule each, PNG + SVG, in the report.


rule plot_density:
    input:
        table="results/{dataset}/ingest/table.parquet",
    output:
        png=report(
            "results/{dataset}/figures/density.png",
            caption="../report/density.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/density.svg",
    log:
        "logs/plot_density/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
        sample=config["eda"]["density_sample"],
        seed=config["eda"]["seed"],
    script:
        "../scripts/plot_density.py"


rule plot_correlation:
    input:
        correlation="results/{dataset}/features/correlation.parquet",
    output:
        png=report(
            "results/{dataset}/figures/correlation.png",
            caption="../report/correlation.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/correlation.svg",
    log:
        "logs/plot_correlation/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/plot_correlation.py"


rule plot_target_density:
    input:
        # The test split is deliberately not an input: it stays unseen until evaluation.
        train="results/{dataset}/split/train.parquet",
        validation="results/{dataset}/split/validation.parquet",
        features="results/{dataset}/features/features.json",
    output:
        png=report(
            "results/{dataset}/figures/target_density.png",
            caption="../report/target_density.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/target_density.svg",
    log:
        "logs/plot_target_density/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/plot_target_density.py"


rule plot_tsne:
    input:
        train="results/{dataset}/split/train.parquet",
        features="results/{dataset}/features/features.json",
    output:
        png=report(
            "results/{dataset}/figures/tsne_{dims}d.png",
            caption="../report/tsne.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/tsne_{dims}d.svg",
    log:
        "logs/plot_tsne/{dataset}_{dims}d.log",
    benchmark:
        "benchmarks/plot_tsne/{dataset}_{dims}d.tsv"
    wildcard_constraints:
        dims="2|3",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
        sample=config["eda"]["tsne_sample"],
        perplexity=config["eda"]["tsne_perplexity"],
        max_iter=config["eda"]["tsne_max_iter"],
        seed=config["eda"]["seed"],
    script:
        "../scripts/plot_tsne.py"


rule plot_scree:
    input:
        explained="results/{dataset}/pca/explained_variance.parquet",
    output:
        png=report(
            "results/{dataset}/figures/scree.png",
            caption="../report/scree.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/scree.svg",
    log:
        "logs/plot_scree/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
        threshold=config["pca"]["variance_threshold"],
    script:
        "../scripts/plot_scree.py"


rule plot_height_map:
    input:
        height_maps="results/{dataset}/ingest/height_maps.parquet",
    output:
        png=report(
            "results/{dataset}/figures/height_map.png",
            caption="../report/height_map.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg="results/{dataset}/figures/height_map.svg",
    log:
        "logs/plot_height_map/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/plot_height_map.py"
