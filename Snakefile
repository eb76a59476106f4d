# wheelgp: Gaussian-process models for wheel locomotion, from raw runs to every thesis result.
# `snakemake -j2` rebuilds everything for config/config.yaml; see README.md.


from snakemake.utils import min_version

min_version("9.0")


# The library of this checkout, for the workflow and (through PYTHONPATH) every job: an
# installed wheelgp of another checkout must not be the one that runs.
include: "workflow/rules/library.smk"


# The default study, or the --configfile studies as overlays over it (wheelgp/study.py: a
# mapping merges key by key, null removes a key, `datasets` is replaced as a whole). Snakemake's
# own `configfile:` would merge every key, so a smaller study would inherit the default's
# datasets: the overlays are merged here instead.
if workflow.config_settings.configfiles:
    config.clear()
    config.update(
        overlay_study(
            "config/config.yaml",
            workflow.config_settings.configfiles,
            workflow.config_settings.config,
        )
    )
else:

    configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/ingest.smk"
include: "workflow/rules/split.smk"
include: "workflow/rules/features.smk"
include: "workflow/rules/pca.smk"
include: "workflow/rules/eda.smk"
include: "workflow/rules/search.smk"
include: "workflow/rules/evaluate.smk"
include: "workflow/rules/tables.smk"
include: "workflow/rules/multifidelity.smk"
include: "workflow/rules/surrogate.smk"


rule all:
    default_target: True
    input:
        get_final_output(),
