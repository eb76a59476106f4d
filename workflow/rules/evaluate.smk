# Evaluation on the test set of each repeat: the only rules that read it (with pca_scores, which
# only transforms).


rule evaluate:
    input:
        **model_inputs("train", "validation", "test"),
        kernel=repeat_path("search/{method}/kernel.json"),
    output:
        metrics=repeat_path("evaluate/{method}/metrics.parquet"),
        timings=repeat_path("evaluate/{method}/timings.parquet"),
        fitted=repeat_path("evaluate/{method}/fitted.json"),
        predictions=repeat_path("evaluate/{method}/predictions.parquet"),
        posterior=repeat_path("evaluate/{method}/posterior.json"),
        posterior_arrays=repeat_path("evaluate/{method}/posterior.npz"),
    log:
        repeat_log("evaluate", "{method}"),
    benchmark:
        repeat_benchmark("evaluate", "{method}")
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    resources:
        mem_mb=2000,
    params:
        settings=lambda w: evaluate_settings(w.method),
        seed=config["evaluate"]["seed"],
    script:
        "../scripts/evaluate.py"


rule evaluate_peers:
    input:
        **model_inputs("train", "validation", "test"),
    output:
        metrics=repeat_path("peers/metrics.parquet"),
        timings=repeat_path("peers/timings.parquet"),
        fitted=repeat_path("peers/fitted.json"),
        predictions=repeat_path("peers/predictions.parquet"),
        runs=repeat_path("peers/test_runs.parquet"),
        posterior=repeat_path("peers/posterior.json"),
        posterior_arrays=repeat_path("peers/posterior.npz"),
    log:
        repeat_log("evaluate_peers"),
    benchmark:
        repeat_benchmark("evaluate_peers")
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    params:
        settings=config["evaluate"]["settings"],
        seed=config["evaluate"]["seed"],
    script:
        "../scripts/evaluate_peers.py"


rule learning_curve:
    # Every method's curve of one dataset and repeat in one job, then their figure: a job per
    # method would import the GP stack once per method for a few seconds of fits each.
    input:
        **model_inputs("train", "test"),
        kernels=per_method(repeat_path("search/{method}/kernel.json")),
        fitted=per_method(repeat_path("evaluate/{method}/fitted.json")),
    output:
        curves=per_method(repeat_path("learning_curve/{method}.parquet")),
        png=report(
            repeat_path("figures/learning_curves.png"),
            caption="../report/learning_curves.rst",
            category="4 Evaluation",
            subcategory="{dataset}, repeat {repeat}",
        ),
        svg=repeat_path("figures/learning_curves.svg"),
    log:
        repeat_log("learning_curve"),
    benchmark:
        repeat_benchmark("learning_curve")
    # as long as a search: started as soon as it is ready (rule search)
    priority: 1
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    params:
        methods=METHODS,
        settings=config["evaluate"]["settings"],
        seed=config["evaluate"]["seed"],
        label=dataset_label,
        score="fraction_of_full",
    script:
        "../scripts/learning_curve.py"


rule compare_inputs:
    # Derived vs thesis inputs: a few models on both input sets (repeat 0 by default).
    input:
        **model_inputs("train", "validation", "test"),
        derived=dataset_path("derive/columns.csv"),
        fitted=per_method(repeat_path("evaluate/{method}/fitted.json")),
        final=per_method(repeat_path("evaluate/{method}/predictions.parquet")),
        peers=repeat_path("peers/predictions.parquet"),
    output:
        predictions=repeat_path("inputs/predictions.parquet"),
        metrics=repeat_path("inputs/metrics.parquet"),
        info=repeat_path("inputs/info.json"),
        png=report(
            repeat_path("figures/force_over_time.png"),
            caption="../report/force_over_time.rst",
            category="4 Evaluation",
            subcategory="{dataset}",
        ),
        svg=repeat_path("figures/force_over_time.svg"),
    log:
        repeat_log("compare_inputs"),
    benchmark:
        repeat_benchmark("compare_inputs")
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    params:
        methods=METHODS,
        settings=config["evaluate"]["settings"],
        seed=config["evaluate"]["seed"],
        label=dataset_label,
        dt=lambda w: derived_settings(w.dataset)["time_step"],
    script:
        "../scripts/compare_inputs.py"
