rule pca:
    input:
        # Fitted on the training runs alone; the other splits are only transformed (pca_scores).
        train="results/{dataset}/split/train.parquet",
        features="results/{dataset}/features/features.json",
    output:
        model="results/{dataset}/pca/model.json",
        explained="results/{dataset}/pca/explained_variance.parquet",
        csv=report(
            "results/{dataset}/pca/explained_variance.csv",
            caption="../report/pca_table.rst",
            category="2 Exploratory analysis",
            subcategory="{dataset}",
        ),
        loadings="results/{dataset}/pca/loadings.csv",
        features="results/{dataset}/pca/features.json",
    log:
        "logs/pca/{dataset}.log",
    conda:
        "../envs/wheelgp.yaml"
    params:
        threshold=config["pca"]["variance_threshold"],
    script:
        "../scripts/pca.py"


rule pca_scores:
    input:
        split="results/{dataset}/split/{split}.parquet",
        model="results/{dataset}/pca/model.json",
        features="results/{dataset}/features/features.json",
    output:
        scores="results/{dataset}/pca/{split}.parquet",
    log:
        "logs/pca_scores/{dataset}_{split}.log",
    conda:
        "../envs/wheelgp.yaml"
    script:
        "../scripts/pca_scores.py"
