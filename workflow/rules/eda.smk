# Exploratory figures (thesis section 3.4), one rule each, PNG + SVG, in the report. The density
# and height-map figures describe the whole dataset; the others show one split repeat.


rule plot_density:
    input:
        table=dataset_path("ingest/table.parquet"),
    output:
        png=report(
            dataset_path("figures/density.png"),
            caption="../report/density.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg=dataset_path("figures/density.svg"),
    log:
        dataset_log("plot_density"),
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
        correlation=repeat_path("features/correlation.parquet"),
    output:
        png=report(
            repeat_path("figures/correlation.png"),
            caption="../report/correlation.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        svg=repeat_path("figures/correlation.svg"),
    log:
        repeat_log("plot_correlation"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/plot_correlation.py"


rule plot_target_density:
    input:
        # The test split is deliberately not an input: it stays unseen until evaluation.
        train=repeat_path("split/train.parquet"),
        validation=repeat_path("split/validation.parquet"),
        features=repeat_path("features/features.json"),
    output:
        png=report(
            repeat_path("figures/target_density.png"),
            caption="../report/target_density.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        svg=repeat_path("figures/target_density.svg"),
    log:
        repeat_log("plot_target_density"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/plot_target_density.py"


rule plot_tsne:
    input:
        train=repeat_path("split/train.parquet"),
        features=repeat_path("features/features.json"),
    output:
        png=report(
            repeat_path("figures/tsne_{dims}d.png"),
            caption="../report/tsne.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        svg=repeat_path("figures/tsne_{dims}d.svg"),
    log:
        repeat_log("plot_tsne", "{dims}d"),
    benchmark:
        repeat_benchmark("plot_tsne", "{dims}d")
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
        explained=repeat_path("pca/explained_variance.parquet"),
    output:
        png=report(
            repeat_path("figures/scree.png"),
            caption="../report/scree.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        svg=repeat_path("figures/scree.svg"),
    log:
        repeat_log("plot_scree"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
        threshold=config["pca"]["variance_threshold"],
    script:
        "../scripts/plot_scree.py"


rule plot_height_map:
    input:
        height_maps=dataset_path("ingest/height_maps.parquet"),
    output:
        png=report(
            dataset_path("figures/height_map.png"),
            caption="../report/height_map.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        svg=dataset_path("figures/height_map.svg"),
    log:
        dataset_log("plot_height_map"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
    script:
        "../scripts/plot_height_map.py"
