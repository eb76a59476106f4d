"""Snakemake script: the overall comparison of every split repeat, and its summary over repeats.

Per repeat: every method's final model, the basic model and the peers on that repeat's test
runs, all datasets, each metric with its by-run bootstrap interval and the paired differences
to the references; each dataset's per-run table and the calibration table. Then the mean and
spread of each row over the repeats, on a page that links the per-repeat tables, and every
comparison pooled over the repeats (test runs resampled within each repeat; the same on the
validation runs where the predictions hold them).

Expects:
    input.metrics      evaluate's metrics Parquet files (every dataset, method and repeat)
    input.peers        evaluate_peers' metrics Parquet files (every dataset and repeat)
    input.predictions  evaluate's test predictions (every dataset, method and repeat)
    input.peer_predictions  evaluate_peers' test predictions (every dataset and repeat)
    input.runs         evaluate_peers' per-test-run regimes (every dataset and repeat)
    input.fitted       evaluate's fitted.json files, in the order of params.fitted_keys
    input.peer_fitted  evaluate_peers' fitted.json files (every dataset and repeat)
    input.features     the feature selection's features.json, in the order of params.features_keys
    input.derived      the derive stage's columns.csv of each of params.datasets
    params.repeats     the repeat numbers, in the order of the per-repeat outputs
    params.links       each repeat's overall.md relative to the summary page
    params.intervals   config["evaluate"]["intervals"]: resamples, seed, level
    params.labels      {dataset: display name}
    params.units       {dataset: run | group | row}: what its test "runs" are (tables: groups, rows)
    params.runs_keys   [dataset, repeat] of each per-run output, in their order
    params.fitted_keys    [dataset, method, repeat] of each input.fitted
    params.features_keys  [dataset, repeat] of each input.features and input.peer_fitted
    params.datasets    the datasets, in the order of input.derived
    params.model_inputs   config["model"]["inputs"] (``features`` or ``pca``)
    output.parquet, output.csv, output.markdown   lists, one file per repeat
    output.calibration           list, one Parquet per repeat
    output.runs_parquet, output.runs_csv, output.runs_markdown   lists, per runs_keys
    output.summary_parquet, output.summary_csv, output.summary_markdown
    output.pooled_parquet, output.pooled_csv   every comparison pooled over the repeats
    log[0]
"""

import time

import pandas as pd

from wheelgp.io import read_json, write_csv, write_parquet, write_text
from wheelgp.logs import log_to
from wheelgp.tables import repeats_summary, write_table_files
from wheelgp.tables.evaluation import (
    calibration_table,
    entry_transforms,
    input_set_label,
    interval_settings,
    overall_markdown,
    overall_table,
    per_run_table,
    pooled_best_peer,
    pooled_markdown,
    pooled_table,
    predictions_of_split,
    repeats_verdicts,
    split_bootstraps,
)

log = log_to(snakemake.log[0], "table_overall")


def read_all(paths):
    return pd.concat([pd.read_parquet(p) for p in paths], ignore_index=True)


def of_repeat(frame, repeat):
    return frame[frame["repeat"] == repeat].drop(columns="repeat")


repeats = list(snakemake.params.repeats)
labels = snakemake.params.labels
intervals = interval_settings(snakemake.params.intervals)
gp, peers = read_all(snakemake.input.metrics), read_all(snakemake.input.peers)
all_gp_predictions = read_all(snakemake.input.predictions)
all_peer_predictions = read_all(snakemake.input.peer_predictions)
gp_predictions = predictions_of_split(all_gp_predictions, "test")
peer_predictions = predictions_of_split(all_peer_predictions, "test")
regimes = read_all(snakemake.input.runs)
runs_outputs = {
    (dataset, repeat): files
    for (dataset, repeat), *files in zip(
        snakemake.params.runs_keys,
        snakemake.output.runs_parquet,
        snakemake.output.runs_csv,
        snakemake.output.runs_markdown,
        strict=True,
    )
}
derived = {
    d: pd.read_csv(p)["column"].tolist()
    for d, p in zip(snakemake.params.datasets, snakemake.input.derived, strict=True)
}
fitted = {
    tuple(key): read_json(p)
    for key, p in zip(snakemake.params.fitted_keys, snakemake.input.fitted, strict=True)
}
features, peer_fitted = {}, {}
for key, f, p in zip(
    snakemake.params.features_keys,
    snakemake.input.features,
    snakemake.input.peer_fitted,
    strict=True,
):
    features[tuple(key)], peer_fitted[tuple(key)] = read_json(f)["features"], read_json(p)
units = snakemake.params.units
as_pcs = " (as their principal components)" if snakemake.params.model_inputs == "pca" else ""
tables, test_bootstraps, validation_bootstraps = {}, {}, {}
for i, repeat in enumerate(repeats):
    start = time.perf_counter()
    datasets = sorted({d for d, r in features if r == repeat})
    table, bootstraps = overall_table(
        of_repeat(gp, repeat),
        of_repeat(peers, repeat),
        of_repeat(gp_predictions, repeat),
        of_repeat(peer_predictions, repeat),
        intervals,
        inputs={
            d: input_set_label(features[(d, repeat)], derived[d], units[d] != "run") + as_pcs
            for d in datasets
        },
        transforms={
            d: entry_transforms(
                {m: f for (fd, m, r), f in fitted.items() if fd == d and r == repeat},
                peer_fitted[(d, repeat)],
            )
            for d in datasets
        },
    )
    log.info(
        "repeat %d: bootstrap of %d datasets, %.2f s",
        repeat,
        len(bootstraps),
        time.perf_counter() - start,
    )
    table.insert(1, "repeat", repeat)
    write_parquet(table, snakemake.output.parquet[i])
    write_csv(table, snakemake.output.csv[i])
    write_text(
        overall_markdown(table, labels, intervals["level"], repeat=repeat, units=units),
        snakemake.output.markdown[i],
    )
    calibration = []
    for dataset, boot in bootstraps.items():
        block = table[table["dataset"] == dataset]
        calibration.append(
            calibration_table(dataset, boot, dict(zip(block["entry"], block["kind"], strict=True)))
        )
        runs = per_run_table(
            block,
            boot,
            of_repeat(regimes, repeat).query("dataset == @dataset").drop(columns="dataset"),
        )
        write_table_files(
            runs,
            *runs_outputs[(dataset, repeat)],
            title=(
                f"{labels.get(dataset, dataset)}, split repeat {repeat}: "
                f"each test {units[dataset]}'s RMSE and 95 % coverage"
            ),
        )
    write_parquet(pd.concat(calibration, ignore_index=True), snakemake.output.calibration[i])
    missed = table[(table["kind"] == "final") & ~table["meets_goal"]]
    finals = int((table["kind"] == "final").sum())
    log.info("repeat %d: %d of %d final models miss the goal", repeat, len(missed), finals)
    tables[repeat] = table
    test_bootstraps[repeat] = bootstraps
    validation_gp = of_repeat(predictions_of_split(all_gp_predictions, "validation"), repeat)
    if len(validation_gp):
        validation_bootstraps[repeat] = split_bootstraps(
            validation_gp,
            of_repeat(predictions_of_split(all_peer_predictions, "validation"), repeat),
            intervals,
        )

start = time.perf_counter()
pooled = pooled_table(tables, test_bootstraps)
if len(validation_bootstraps) == len(repeats):
    best_peers = {d: pooled_best_peer(tables, d) for d in pooled["dataset"].unique()}
    validation = pooled_table(tables, validation_bootstraps, "validation", peers=best_peers)
    pooled = pd.concat([pooled, validation], ignore_index=True)
log.info("pooled comparisons over %d repeat(s): %.2f s", len(repeats), time.perf_counter() - start)
write_parquet(pooled, snakemake.output.pooled_parquet)
write_csv(pooled, snakemake.output.pooled_csv)

links = ", ".join(
    f"[repeat {r}]({link})" for r, link in zip(repeats, snakemake.params.links, strict=True)
)
verdicts = repeats_verdicts(tables, units)
lines = []
for dataset, rows in verdicts.groupby("dataset", sort=True):
    lines.append(
        f"**{labels.get(dataset, dataset)}**, verdict of each split"
        f" (by-{units[dataset]} intervals):"
    )
    lines += [f"- repeat {r.repeat}: {r.verdict}" for r in rows.itertuples()]
    lines.append("")
    lines.append(pooled_markdown(pooled[pooled["dataset"] == dataset], labels, units=units))
write_table_files(
    repeats_summary(tables),
    snakemake.output.summary_parquet,
    snakemake.output.summary_csv,
    snakemake.output.summary_markdown,
    title="Test-set comparison over split repeats: mean and spread",
    footer=(
        f"Mean and sample standard deviation over {len(repeats)} seeded split(s) by run"
        " (a table dataset's runs are its groups, or its rows; nan with one split);"
        " `meets_goal_repeats`: in how many splits the row met the goal,"
        " `beats_<reference>_repeats`: in how many the 95 % by-run bootstrap"
        " interval of its RMSE and NLPD differences to the reference lay below zero;"
        " `white_noise_*`: a GP's fitted white-noise variance over the target's. The"
        " spread shows how much the choice of test runs alone moves a number; a model beats"
        " another only where the by-run bootstrap interval of their difference excludes"
        f" zero. Per-repeat tables, with every value's interval: {links}. Pooled: the mean over"
        " the splits of a paired difference, with a 95 % interval from a bootstrap that"
        " resamples the runs within each split (the splits are strata); better or worse where"
        " that interval excludes zero, level where it holds it (every pair in `pooled.csv`)."
        "\n\n" + "\n".join(lines)
    ),
)
