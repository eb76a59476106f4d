# wheelgp: Gaussian-process models for wheel locomotion, from raw runs to every thesis result.
# `snakemake -j2` rebuilds everything for config/config.yaml; see README.md.


from snakemake.utils import min_version

min_version("9.0")


# The default study, unless --configfile names another one: Snakemake would otherwise merge the
# two, and a smaller study would inherit the default's datasets.
if not workflow.config_settings.configfiles:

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
