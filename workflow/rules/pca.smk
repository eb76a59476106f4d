rule pca:
    input:
        # Fitted on the training runs alone; the other splits are only transformed (pca_scores).
        train=repeat_path("split/train.parquet"),
        features=repeat_path("features/features.json"),
    output:
        model=repeat_path("pca/model.json"),
        explained=repeat_path("pca/explained_variance.parquet"),
        csv=report(
            repeat_path("pca/explained_variance.csv"),
            caption="../report/pca_table.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}, repeat {repeat}",
        ),
        loadings=repeat_path("pca/loadings.csv"),
        features=repeat_path("pca/features.json"),
    log:
        repeat_log("pca"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        threshold=config["pca"]["variance_threshold"],
    script:
        "../scripts/pca.py"


rule pca_scores:
    input:
        split=repeat_path("split/{split}.parquet"),
        model=repeat_path("pca/model.json"),
        features=repeat_path("features/features.json"),
    output:
        scores=repeat_path("pca/{split}.parquet"),
    log:
        repeat_log("pca_scores", "{split}"),
    conda:
        "../envs/wheelgp.yaml"
    script:
        "../scripts/pca_scores.py"
