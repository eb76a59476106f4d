"""Snakemake script: the deployable surrogate of one dataset, chosen on the validation runs.

Expects (rule with wildcard ``dataset``):
    input.posteriors, input.arrays   every candidate's posterior (JSON + NPZ), in
                     params.settings["candidates"] order (the methods' final GPs, then se_ard)
    input.predictions  the same candidates' test predictions (the card's test accuracy)
    input.train, input.test   split tables (ingest + derived columns) of repeat 0
    input.validation  the model-input table of the validation runs (features or PCA scores)
    input.derived    the derive rule's columns.csv (which columns are derived)
    input.features   features.json; input.pca  the PCA model (with model.inputs: pca)
    input.cost       the simulator's cost.json (simulated datasets)
    params.settings  candidates, model, target, derive, excluded, evaluate_settings,
                     intervals, repeat, config_hash
    params.folder    the surrogate folder (as a user loads it)
    output.meta, output.arrays, output.selection, output.card
"""

import pandas as pd

from wheelgp.contract import RUN_ID, STEP
from wheelgp.evaluate.models import design_matrix
from wheelgp.evaluate.settings import resolve_settings
from wheelgp.io import read_json, write_csv, write_text
from wheelgp.logs import log_to
from wheelgp.surrogate.build import (
    build_surrogate,
    choose_posterior,
    reproduction,
    surrogate_card,
    test_summary,
)
from wheelgp.surrogate.model import Surrogate
from wheelgp.surrogate.posterior import read_posterior

log = log_to(snakemake.log[0], "surrogate")
params = snakemake.params.settings
names = params["candidates"]
features = read_json(snakemake.input.features)
pca = read_json(snakemake.input.pca) if "pca" in snakemake.input.keys() else None
model_inputs = [f"PC{i + 1}" for i in range(pca["n_components"])] if pca else features["features"]
candidates = {
    name: read_posterior(j, a)
    for name, j, a in zip(names, snakemake.input.posteriors, snakemake.input.arrays, strict=True)
}
validation = pd.read_parquet(snakemake.input.validation)
X_val, y_val = design_matrix(validation, model_inputs, params["target"], "validation")
criterion = resolve_settings(params["evaluate_settings"])["criterion"]
chosen, selection = choose_posterior(candidates, X_val, y_val, criterion, params["model"])
log.info("validation scores (%s)\n%s", criterion, selection.to_string(index=False))

train = pd.read_parquet(snakemake.input.train)
# the columns a new row must hold: the ingest table's inputs (no derived, target or leak column)
made = set(pd.read_csv(snakemake.input.derived)["column"].dropna())
raw_columns = [
    c for c in train.columns if c not in {RUN_ID, STEP, *params["excluded"]} and c not in made
]
provenance = {
    "dataset": snakemake.wildcards.dataset,
    "repeat": params["repeat"],
    "config_hash": params["config_hash"],
    "criterion": criterion,
    "source": f"{'peers (se_ard)' if chosen == 'se_ard' else f'evaluate/{chosen} (final)'}",
    "unit": params["unit"],
}
if "cost" in snakemake.input.keys():
    cost = read_json(snakemake.input.cost)
    provenance["simulator_seconds_per_run"] = cost["seconds_per_run"]
    provenance["simulator_steps_per_run"] = int(train.groupby(RUN_ID).size().median())
surrogate = build_surrogate(
    name=chosen,
    posterior=candidates[chosen],
    train=train,
    features=features["features"],
    target=params["target"],
    derive_settings=params["derive"],
    excluded=params["excluded"],
    pca=pca,
    model_inputs=model_inputs,
    selection=selection,
    provenance=provenance,
    raw_columns=raw_columns,
)
# the chosen model's own test predictions: the card's accuracy and the reproduction check
index = names.index(chosen)
predictions = pd.read_parquet(snakemake.input.predictions[index])
predictions = predictions[predictions["model"] == ("se_ard" if chosen == "se_ard" else "final")]
intervals = params["intervals"]
surrogate.meta["test"] = test_summary(
    predictions, intervals["resamples"], intervals["seed"], intervals["level"]
)
test = pd.read_parquet(snakemake.input.test)
if not surrogate.needs_height_map:
    surrogate.meta["reproduction"] = reproduction(
        surrogate, test, predictions[[RUN_ID, STEP, "mean", "std"]]
    )
    log.info("reproduction of the test predictions: %s", surrogate.meta["reproduction"])
surrogate.save(snakemake.output.meta.rsplit("/", 1)[0])
reloaded = Surrogate.load(snakemake.output.meta)
write_csv(selection, snakemake.output.selection)
write_text(surrogate_card(reloaded, snakemake.params.folder), snakemake.output.card)
log.info("deployed %s: %s", chosen, reloaded.describe())
