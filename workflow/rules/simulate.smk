rule simulate:
    output:
        runs=directory("data/simulated/{dataset}"),
        cost="results/{dataset}/simulate/cost.json",
    log:
        "logs/simulate/{dataset}.log",
    benchmark:
        "benchmarks/simulate/{dataset}.tsv"
    conda:
        "../envs/wheelgp.yaml"
    threads: 2
    params:
        fidelity=lambda w: dataset_config(w)["simulate"]["fidelity"],
        n_runs=lambda w: dataset_config(w)["simulate"]["runs"],
        seed=lambda w: dataset_config(w)["simulate"]["seed"],
        soil_mode=lambda w: dataset_config(w)["simulate"]["soil_mode"],
        fmt=lambda w: dataset_config(w)["simulate"]["format"],
        n_steps=lambda w: dataset_config(w)["simulate"]["steps"],
    script:
        "../scripts/simulate.py"
