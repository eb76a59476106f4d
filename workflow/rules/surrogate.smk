# The deployable surrogate of each dataset (split repeat 0): the posterior of one final GP or
# of the SE-ARD peer, chosen on the validation runs, with the input chain and the training
# domain; the evaluation jobs wrote every candidate's posterior, so nothing is refitted.


rule surrogate:
    input:
        unpack(surrogate_inputs),
    output:
        meta=surrogate_path("surrogate.json"),
        arrays=surrogate_path("arrays.npz"),
        selection=surrogate_path("selection.csv"),
        card=report(
            surrogate_path("card.md"),
            caption="../report/surrogate.rst",
            category="6 Surrogate",
            subcategory="{dataset}",
        ),
    log:
        dataset_log("surrogate"),
    benchmark:
        dataset_benchmark("surrogate")
    conda:
        "../envs/wheelgp.yaml"
    threads: 1
    params:
        settings=surrogate_params,
        folder=lambda w: surrogate_path("", w.dataset).rstrip("/"),
    script:
        "../scripts/surrogate.py"
