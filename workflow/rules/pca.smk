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
    # cheap, and the end of the study waits on it (tables, figures): started when ready
    priority: 1
    conda:
        "../envs/wheelgp.yaml"
    params:
        threshold=config["pca"]["variance_threshold"],
    script:
        "../scripts/pca.py"


rule pca_scores:
    # One job for the three splits (each only transformed): a job per split would cost more
    # start-up than work.
    input:
        splits=expand(
            repeat_path("split/{split}.parquet"), split=SPLITS, allow_missing=True
        ),
        model=repeat_path("pca/model.json"),
        features=repeat_path("features/features.json"),
    output:
        scores=expand(
            repeat_path("pca/{split}.parquet"), split=SPLITS, allow_missing=True
        ),
    log:
        repeat_log("pca_scores"),
    # as pca
    priority: 1
    conda:
        "../envs/wheelgp.yaml"
    script:
        "../scripts/pca_scores.py"
