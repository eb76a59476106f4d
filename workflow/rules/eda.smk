# Exploratory figures of one split repeat (thesis section 3.4), PNG + SVG, in the report: the
# cheap ones in one job, the t-SNE embeddings in another (costly, benchmarked). The density
# and height-map figures describe the whole dataset: rule describe draws them.


rule plot_eda:
    input:
        correlation=repeat_path("features/correlation.parquet"),
        # The test split is deliberately not an input: it stays unseen until evaluation.
        train=repeat_path("split/train.parquet"),
        validation=repeat_path("split/validation.parquet"),
        features=repeat_path("features/features.json"),
        explained=repeat_path("pca/explained_variance.parquet"),
    output:
        correlation_png=report(
            repeat_path("figures/correlation.png"),
            caption="../report/correlation.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        correlation_svg=repeat_path("figures/correlation.svg"),
        target_density_png=report(
            repeat_path("figures/target_density.png"),
            caption="../report/target_density.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        target_density_svg=repeat_path("figures/target_density.svg"),
        scree_png=report(
            repeat_path("figures/scree.png"),
            caption="../report/scree.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        scree_svg=repeat_path("figures/scree.svg"),
    log:
        repeat_log("plot_eda"),
    # as pca
    priority: 1
    conda:
        "../envs/wheelgp.yaml"
    params:
        label=dataset_label,
        threshold=config["pca"]["variance_threshold"],
    script:
        "../scripts/plot_eda.py"


rule plot_tsne:
    input:
        train=repeat_path("split/train.parquet"),
        features=repeat_path("features/features.json"),
    output:
        png=report(
            expand(
                repeat_path("figures/tsne_{dims}d.png"),
                dims=TSNE_DIMS,
                allow_missing=True,
            ),
            caption="../report/tsne.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        svg=expand(
            repeat_path("figures/tsne_{dims}d.svg"), dims=TSNE_DIMS, allow_missing=True
        ),
    log:
        repeat_log("plot_tsne"),
    benchmark:
        repeat_benchmark("plot_tsne")
    # ready right after the split and about as long as a search: started early (rule search)
    priority: 1
    conda:
        "../envs/wheelgp.yaml"
    params:
        dims=TSNE_DIMS,
        label=dataset_label,
        sample=config["eda"]["tsne_sample"],
        perplexity=config["eda"]["tsne_perplexity"],
        max_iter=config["eda"]["tsne_max_iter"],
        seed=config["eda"]["seed"],
    script:
        "../scripts/plot_tsne.py"
