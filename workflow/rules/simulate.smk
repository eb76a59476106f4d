# One simulate rule per simulated dataset (simulate_<dataset>): the run count differs per
# dataset, and every run file is a declared output, so editing or deleting one reruns that
# dataset's chain. Add an output here and write it in scripts/simulate.py to extend it.


for name in SIMULATED:

    rule:
        name:
            f"simulate_{name}"
        output:
            runs=simulated_run_files(name),
            cost=dataset_path("simulate/cost.json", name),
        log:
            dataset_log("simulate", name),
        benchmark:
            dataset_benchmark("simulate", name)
        # first: a two-core job starts only when both cores are free, and every other job
        # of its dataset waits on it; run late, it leaves a core idle while the rest drains
        priority: 2
        conda:
            "../envs/wheelgp.yaml"
        threads: simulate_threads(name)
        params:
            **simulate_params(name),
        script:
            "../scripts/simulate.py"
