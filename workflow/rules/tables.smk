# The thesis's result tables (3.3-3.10) and the overall comparison, per split repeat; the
# summary over repeats; where the time goes.


rule table_dataset:
    # Every per-method table and the kernels of one dataset and repeat in one job (a job per
    # method would cost more start-up than work): a method's tables, then the kernels.
    input:
        metrics=per_method(repeat_path("evaluate/{method}/metrics.parquet")),
        timings=per_method(repeat_path("evaluate/{method}/timings.parquet")),
        fitted=per_method(repeat_path("evaluate/{method}/fitted.json")),
        kernels=per_method(repeat_path("search/{method}/kernel.json")),
        infos=per_method(repeat_path("search/{method}/info.json")),
        features=model_inputs()["features"],
    output:
        parquet=per_method(repeat_table("{dataset}/models_{method}.parquet")),
        csv=per_method(repeat_table("{dataset}/models_{method}.csv")),
        markdown=report(
            per_method(repeat_table("{dataset}/models_{method}.md")),
            caption="../report/table_method.rst",
            category="4 Evaluation",
            subcategory="{dataset}, repeat {repeat}",
        ),
        times_csv=per_method(repeat_table("{dataset}/times_{method}.csv")),
        times_markdown=per_method(repeat_table("{dataset}/times_{method}.md")),
        kernels_parquet=repeat_table("{dataset}/kernels.parquet"),
        kernels_csv=repeat_table("{dataset}/kernels.csv"),
        kernels_markdown=report(
            repeat_table("{dataset}/kernels.md"),
            caption="../report/table_kernels.rst",
            category="3 Kernel search",
            subcategory="{dataset}, repeat {repeat}",
        ),
    log:
        repeat_log("table_dataset"),
    conda:
        "../envs/wheelgp.yaml"
    params:
        methods=METHODS,
        label=dataset_label,
    script:
        "../scripts/table_dataset.py"


rule table_overall:
    # One cheap job for every repeat (a job more per repeat would cost more start-up than work).
    input:
        metrics=expand(
            repeat_path("evaluate/{method}/metrics.parquet"),
            dataset=DATASETS,
            method=METHODS,
            repeat=REPEATS,
        ),
        peers=expand(
            repeat_path("peers/metrics.parquet"), dataset=DATASETS, repeat=REPEATS
        ),
        predictions=expand(
            repeat_path("evaluate/{method}/predictions.parquet"),
            dataset=DATASETS,
            method=METHODS,
            repeat=REPEATS,
        ),
        peer_predictions=expand(
            repeat_path("peers/predictions.parquet"), dataset=DATASETS, repeat=REPEATS
        ),
        runs=expand(
            repeat_path("peers/test_runs.parquet"), dataset=DATASETS, repeat=REPEATS
        ),
        fitted=expand(
            repeat_path("evaluate/{method}/fitted.json"),
            dataset=DATASETS,
            method=METHODS,
            repeat=REPEATS,
        ),
        peer_fitted=expand(
            repeat_path("peers/fitted.json"), dataset=DATASETS, repeat=REPEATS
        ),
        features=expand(
            repeat_path("features/features.json"), dataset=DATASETS, repeat=REPEATS
        ),
        derived=expand(dataset_path("derive/columns.csv"), dataset=DATASETS),
    output:
        parquet=per_repeat(repeat_table("overall.parquet")),
        csv=per_repeat(repeat_table("overall.csv")),
        markdown=report(
            per_repeat(repeat_table("overall.md")),
            caption="../report/table_overall.rst",
            category="4 Evaluation",
        ),
        calibration=per_repeat(repeat_table("calibration.parquet")),
        runs_parquet=per_dataset_repeat("runs.parquet"),
        runs_csv=per_dataset_repeat("runs.csv"),
        runs_markdown=report(
            per_dataset_repeat("runs.md"),
            caption="../report/table_runs.rst",
            category="4 Evaluation",
        ),
        summary_parquet=table_path("overall.parquet"),
        summary_csv=table_path("overall.csv"),
        summary_markdown=report(
            table_path("overall.md"),
            caption="../report/table_repeats.rst",
            category="4 Evaluation",
        ),
        pooled_parquet=table_path("pooled.parquet"),
        pooled_csv=table_path("pooled.csv"),
    log:
        study_log("table_overall"),
    benchmark:
        study_benchmark("table_overall")
    conda:
        "../envs/wheelgp.yaml"
    params:
        repeats=[int(r) for r in REPEATS],
        links=repeat_table_links("overall.md"),
        intervals=config["evaluate"]["intervals"],
        labels={d: config["datasets"][d].get("label", d) for d in DATASETS},
        units={d: resampled_unit(d) for d in DATASETS},
        runs_keys=[[d, int(r)] for d, r in dataset_repeats()],
        fitted_keys=[[d, m, int(r)] for d in DATASETS for m in METHODS for r in REPEATS],
        features_keys=[[d, int(r)] for d in DATASETS for r in REPEATS],
        datasets=DATASETS,
        model_inputs=config["model"]["inputs"],
    script:
        "../scripts/table_overall.py"


rule plot_comparison:
    input:
        overall=repeat_table("overall.parquet"),
        calibration=repeat_table("calibration.parquet"),
    output:
        png=report(
            repeat_path("figures/comparison.png"),
            caption="../report/comparison.rst",
            category="4 Evaluation",
            subcategory="{dataset}, repeat {repeat}",
        ),
        svg=repeat_path("figures/comparison.svg"),
        calibration_png=report(
            repeat_path("figures/calibration.png"),
            caption="../report/calibration.rst",
            category="4 Evaluation",
            subcategory="{dataset}, repeat {repeat}",
        ),
        calibration_svg=repeat_path("figures/calibration.svg"),
    log:
        repeat_log("plot_comparison"),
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
        parquet=table_path("benchmarks.parquet"),
        csv=table_path("benchmarks.csv"),
        markdown=report(
            table_path("benchmarks.md"),
            caption="../report/benchmarks.rst",
            category="7 Where the time goes",
        ),
    log:
        study_log("benchmark_table"),
    conda:
        "../envs/wheelgp.yaml"
    script:
        "../scripts/benchmark_table.py"


rule table_inputs:
    input:
        metrics=expand(
            repeat_path("inputs/metrics.parquet"), dataset=DATASETS, allow_missing=True
        ),
    output:
        parquet=repeat_table("inputs.parquet"),
        csv=repeat_table("inputs.csv"),
        markdown=report(
            repeat_table("inputs.md"),
            caption="../report/table_inputs.rst",
            category="4 Evaluation",
        ),
    log:
        repeat_log("table_inputs", dataset=None),
    conda:
        "../envs/wheelgp.yaml"
    script:
        "../scripts/table_inputs.py"
