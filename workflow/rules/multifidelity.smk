# Multi-fidelity surrogates: per high-fidelity dataset of a pair and split repeat, then one
# table and two figures per repeat (rule all asks for repeat 0 only).


rule multifidelity:
    input:
        unpack(multifidelity_inputs),
    output:
        per_run=repeat_path("multifidelity/per_run.parquet"),
        rho=repeat_path("multifidelity/rho.parquet"),
        timings=repeat_path("multifidelity/timings.parquet"),
        fitted=repeat_path("multifidelity/fitted.json"),
    log:
        repeat_log("multifidelity"),
    benchmark:
        repeat_benchmark("multifidelity")
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    resources:
        mem_mb=2000,
    params:
        low=lambda w: MULTIFIDELITY_LOW[w.dataset],
        methods=multifidelity_kernel_methods(),
        settings=config["multifidelity"],
        evaluation=config["evaluate"]["settings"],
    script:
        "../scripts/multifidelity.py"


rule multifidelity_report:
    input:
        unpack(multifidelity_report_inputs),
    output:
        table=repeat_table("multifidelity.parquet"),
        markdown=report(
            repeat_table("multifidelity.md"),
            caption="../report/multifidelity_table.rst",
            category="5 Multi-fidelity",
            subcategory="repeat {repeat}",
        ),
        cost=multifidelity_figure("cost.parquet"),
        runs_png=report(
            multifidelity_figure("figures/runs.png"),
            caption="../report/multifidelity_runs.rst",
            category="5 Multi-fidelity",
            subcategory="repeat {repeat}",
        ),
        runs_svg=multifidelity_figure("figures/runs.svg"),
        cost_png=report(
            multifidelity_figure("figures/cost.png"),
            caption="../report/multifidelity_cost.rst",
            category="5 Multi-fidelity",
            subcategory="repeat {repeat}",
        ),
        cost_svg=multifidelity_figure("figures/cost.svg"),
    log:
        repeat_log("multifidelity_report", dataset=None),
    conda:
        "../envs/wheelgp.yaml"
    params:
        pairs=config["multifidelity"]["pairs"],
        cost_datasets=multifidelity_cost_datasets(),
        cost_per_run=config["multifidelity"]["cost_per_run"],
        n_bootstrap=config["multifidelity"]["n_bootstrap"],
        seed=config["multifidelity"]["seed"],
        labels={name: config["datasets"][name].get("label", name) for name in DATASETS},
    script:
        "../scripts/multifidelity_report.py"
