rule pca:
    input:
        train="results/{dataset}/split/train.parquet",
        validation="results/{dataset}/split/validation.parquet",
        test="results/{dataset}/split/test.parquet",
        features="results/{dataset}/features/features.json",
    output:
        explained="results/{dataset}/pca/explained_variance.parquet",
        csv=report(
            "results/{dataset}/pca/explained_variance.csv",
            caption="../report/pca_table.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        loadings="results/{dataset}/pca/loadings.csv",
        features="results/{dataset}/pca/features.json",
        train="results/{dataset}/pca/train.parquet",
        validation="results/{dataset}/pca/validation.parquet",
        test="results/{dataset}/pca/test.parquet",
    log:
        "logs/pca/{dataset}.log",
    params:
        threshold=config["pca"]["variance_threshold"],
    script:
        "../scripts/pca.py"
