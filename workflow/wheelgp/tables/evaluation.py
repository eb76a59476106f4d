"""Result tables of the evaluation stage (thesis Tables 3.3-3.8, the overall comparison per
split repeat, and its summary over repeats).

Every test metric carries a 95 % by-run bootstrap interval
(:mod:`wheelgp.evaluate.intervals`), and every comparison is a paired
difference resampled on the same test runs. A model *beats* a reference
only when the interval of the difference lies below zero.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from wheelgp.evaluate.intervals import (
    INTERVAL_LEVEL,
    N_RESAMPLES,
    RunBootstrap,
    bootstrap_from_predictions,
    coverage_name,
    format_interval,
    interval_cells,
)
from wheelgp.evaluate.peer_kinds import PEER_INPUT_TRANSFORMS

#: Display names of the thesis's three models (Tables 3.3-3.8).
MODEL_LABELS = {"basic": "Basic model", "found": "Found model", "final": "Final model"}
#: Interval of the 95 % coverage that counts as calibrated.
COVERAGE_TARGET = (0.92, 0.98)
#: The plain GP every method must beat (a peer of ``wheelgp.evaluate.peers``).
SE_ARD_PEER = "se_ard"
#: Metrics of the overall table, in order.
OVERALL_METRICS = ("rmse", "mae", "r2", "nlpd", "coverage95")
#: Metrics a final model must beat its references on.
GOAL_METRICS = ("rmse", "nlpd")
#: References of the paired differences: the basic GP, the plain SE-ARD GP, the best peer.
REFERENCES = ("basic", "se_ard", "best_peer")
#: Test metrics of the overall table that the summary over split repeats aggregates.
SUMMARY_METRICS = OVERALL_METRICS
#: Columns the summary also aggregates where every per-repeat table has them (a GP entry's
#: fitted white noise: where it collapses, over the splits).
OPTIONAL_SUMMARY = ("white_noise",)
#: Per-repeat flags the summary counts (how many repeats each holds in).
COUNTED_FLAGS = ("beats_basic", "beats_se_ard", "beats_best_peer", "coverage_ok")


def _by_model(frame: pd.DataFrame, what: str) -> pd.DataFrame:
    missing = sorted(set(MODEL_LABELS) - set(frame["model"]))
    if missing:
        raise ValueError(f"method table: {what} have no row for model(s) {missing}")
    return frame.set_index("model").loc[list(MODEL_LABELS)].reset_index()


def method_table(results: pd.DataFrame, structures: Mapping | None = None) -> pd.DataFrame:
    """One method on one dataset as the thesis prints it (Tables 3.3-3.8), times aside.

    Parameters
    ----------
    results : DataFrame from ``evaluate_method`` (``model, rmse, mae, ...``).
    structures : mapping, optional
        each model's kernel structure (``fitted.json``'s ``structures``): adds a
        ``Kernel`` column. The final model's kernel can differ from the found
        one: it may take another entry of the search's path.

    Returns
    -------
    DataFrame with rows Basic/Found/Final model and columns ``Model, RMSE,
    MAE`` (``Model, Kernel, RMSE, MAE`` with ``structures``): reruns give equal
    contents. The thesis's training-time column is :func:`method_timings`, a
    table of its own.
    """
    frame = _by_model(results[["model", "rmse", "mae"]], "results")
    columns = {"Model": frame["model"].map(MODEL_LABELS)}
    if structures is not None:
        columns["Kernel"] = frame["model"].map(lambda m: structures.get(m, ""))
    columns["RMSE"] = frame["rmse"].to_numpy(dtype=float)
    columns["MAE"] = frame["mae"].to_numpy(dtype=float)
    return pd.DataFrame(columns)


def method_timings(timings: pd.DataFrame) -> pd.DataFrame:
    """The training times of the three models (the time column of Tables 3.3-3.8).

    ``Model, Training time [s]``; the final model's time includes its tuning (as
    the thesis's final times include theirs). Wall-clock: differs between reruns.
    """
    frame = _by_model(timings[["model", "train_seconds"]], "timings")
    return pd.DataFrame(
        {
            "Model": frame["model"].map(MODEL_LABELS),
            "Training time [s]": frame["train_seconds"].to_numpy(dtype=float),
        }
    )


def interval_settings(settings: Mapping | None = None) -> dict:
    """``resamples``, ``seed``, ``level`` of the bootstrap, defaults filled in."""
    given = dict(settings or {})
    return {
        "resamples": int(given.get("resamples", N_RESAMPLES)),
        "seed": int(given.get("seed", 0)),
        "level": float(given.get("level", INTERVAL_LEVEL)),
    }


def comparison_entries(
    gp_predictions: pd.DataFrame, peer_predictions: pd.DataFrame
) -> pd.DataFrame:
    """One dataset's predictions relabelled as table entries (``entry``, ``kind`` columns).

    The basic model is the same fit for every method of a dataset (same rows,
    seed and kernel), so it appears once, taken from the first method in name
    order; each method's final model is entry ``<method>``; each peer keeps
    its name.
    """
    methods = sorted(gp_predictions["method"].unique())
    if not methods:
        raise ValueError("overall table: no GP predictions")
    basic = gp_predictions[
        (gp_predictions["method"] == methods[0]) & (gp_predictions["model"] == "basic")
    ].assign(entry="basic", kind="basic")
    final = gp_predictions[gp_predictions["model"] == "final"].sort_values("method", kind="stable")
    final = final.assign(entry=final["method"], kind="final")
    peers = peer_predictions.assign(entry=peer_predictions["model"], kind="peer")
    return pd.concat([basic, final, peers], ignore_index=True)


def dataset_bootstrap(entries: pd.DataFrame, intervals: Mapping | None = None) -> RunBootstrap:
    """The by-run bootstrap of every entry of one dataset (shared run weights)."""
    options = interval_settings(intervals)
    frame = entries.drop(columns=["model"]).rename(columns={"entry": "model"})
    return bootstrap_from_predictions(
        frame, options["resamples"], options["seed"], options["level"]
    )


def best_peer(boot: RunBootstrap, peers: Sequence[str]) -> str | None:
    """The peer with the lowest test RMSE: the strongest opponent in the table.

    Chosen on the test set, which can only make a "beats" claim harder; no
    model is fitted or tuned with this choice.
    """
    scores = {p: boot.points[p]["rmse"] for p in peers if np.isfinite(boot.points[p]["rmse"])}
    return min(scores, key=lambda p: (scores[p], p)) if scores else None


#: The input set of a dataset without derived columns.
THESIS_INPUTS = "thesis inputs"


#: The input set of a table dataset without derived columns.
TABLE_INPUTS = "the table's columns"


def input_set_label(features: Sequence[str], derived: Sequence[str], table: bool = False) -> str:
    """Which inputs a result used, in words: ``thesis inputs`` or ``thesis inputs + derived: ...``.

    ``features`` are the GP inputs of the dataset (``features.json``),
    ``derived`` the derive stage's columns (``derive/columns.csv``); the
    derived columns the features hold are listed in the features' order. A table
    dataset (``table``) has the table's columns, not the thesis's inputs.
    """
    base = TABLE_INPUTS if table else THESIS_INPUTS
    derived = set(derived)
    used = [c for c in features if c in derived]
    return base if not used else f"{base} + derived: {', '.join(used)}"


def entry_transforms(
    gp_fitted: Mapping[str, Mapping], peer_fitted: Mapping | None = None
) -> dict[str, dict[str, str]]:
    """The input transform of every entry of one dataset's overall table.

    Parameters
    ----------
    gp_fitted : mapping method -> that method's evaluation ``fitted.json``
        (``models.<model>.config.input_scaling``, ``search_input_transform``).
    peer_fitted : the dataset's ``peers/fitted.json`` (its ``models``' names).

    Returns
    -------
    dict entry -> ``{"input_transform": ..., "search_transform": ...}``: the
    basic model (from the first method in name order, as
    :func:`comparison_entries`), each method's final model (its chosen
    ``input_scaling``, and the input transform its search fitted the kernel
    under) and each peer (:data:`wheelgp.evaluate.peer_kinds.PEER_INPUT_TRANSFORMS`;
    ``search_transform`` empty where no search was involved).
    """

    def scaling(record, model):
        config = record.get("models", {}).get(model, {}).get("config", {})
        return config.get("input_scaling", "standard")

    out: dict[str, dict[str, str]] = {}
    methods = sorted(gp_fitted)
    if methods:
        out["basic"] = {
            "input_transform": scaling(gp_fitted[methods[0]], "basic"),
            "search_transform": "",
        }
    for method in methods:
        record = gp_fitted[method]
        out[method] = {
            "input_transform": scaling(record, "final"),
            "search_transform": record.get("search_input_transform", "standard"),
        }
    for name in (peer_fitted or {}).get("models", {}):
        out[name] = {
            "input_transform": PEER_INPUT_TRANSFORMS.get(name, ""),
            "search_transform": "",
        }
    return out


def _dataset_block(dataset, boot, kinds, n_train, status) -> pd.DataFrame:
    peers = [e for e, k in kinds.items() if k == "peer"]
    references = {
        "basic": "basic" if "basic" in kinds else None,
        "se_ard": SE_ARD_PEER if SE_ARD_PEER in kinds else None,
        "best_peer": best_peer(boot, peers),
    }
    low_target, high_target = COVERAGE_TARGET
    rows = []
    for entry, kind in kinds.items():
        row = {
            "dataset": dataset,
            "entry": entry,
            "kind": kind,
            "status": status[entry],
            "n_train": int(n_train[entry]),
            "n_test_runs": boot.n_runs,
            "best_peer": references["best_peer"] or "",
        }
        for _, r in boot.intervals(entry).iterrows():
            if r["metric"] in OVERALL_METRICS:
                row[r["metric"]] = r["value"]
                row[f"{r['metric']}_low"] = r["low"]
                row[f"{r['metric']}_high"] = r["high"]
        beats_all = True
        for name, reference in references.items():
            if reference is None:
                diffs = pd.DataFrame(
                    {"metric": list(GOAL_METRICS), "value": np.nan, "low": np.nan, "high": np.nan}
                ).assign(beats=False)
            else:
                diffs = boot.difference(entry, reference)
            beats = True
            for _, d in diffs[diffs["metric"].isin(GOAL_METRICS)].iterrows():
                column = f"{d['metric']}_vs_{name}"
                row[column], row[f"{column}_low"], row[f"{column}_high"] = (
                    d["value"],
                    d["low"],
                    d["high"],
                )
                beats &= bool(d["beats"])
            # a model is not compared with itself: beating yourself is impossible
            row[f"beats_{name}"] = beats and reference != entry
            beats_all &= row[f"beats_{name}"]
        low, high = row["coverage95_low"], row["coverage95_high"]
        row["coverage_ok"] = bool(low <= high_target and high >= low_target)
        row["meets_goal"] = bool(kind == "final" and beats_all and row["coverage_ok"])
        rows.append(row)
    return pd.DataFrame(rows)


def overall_table(
    gp_results: pd.DataFrame,
    peer_results: pd.DataFrame,
    gp_predictions: pd.DataFrame,
    peer_predictions: pd.DataFrame,
    intervals: Mapping | None = None,
    inputs: Mapping[str, str] | None = None,
    transforms: Mapping[str, Mapping[str, Mapping[str, str]]] | None = None,
) -> tuple[pd.DataFrame, dict[str, RunBootstrap]]:
    """Every method's final model, the basic model and the peers, per dataset, with intervals.

    Parameters
    ----------
    gp_results, peer_results : DataFrame
        the concatenated ``evaluate_method`` / ``evaluate_peers`` results with
        ``dataset`` (and, for the GP, ``method``) columns: status and n_train.
    gp_predictions, peer_predictions : DataFrame
        the matching test predictions (``dataset, [method,] model, run_id,
        step, y, mean, std``).
    intervals : ``{resamples, seed, level}`` of the bootstrap.
    inputs : mapping dataset -> its input set in words (:func:`input_set_label`).
    transforms : mapping dataset -> :func:`entry_transforms` of that dataset.

    Returns
    -------
    table : DataFrame, one row per (dataset, entry): ``dataset, entry, kind``
        (``basic``, ``final``, ``peer``), ``status``, ``noise`` (a GP entry's residual
        model, ``run`` or ``white``, where the results say), ``white_noise`` (a GP
        entry's fitted white-noise variance over the target's, where the results
        say; NaN for the trees), ``inputs`` (the dataset's
        input set), ``input_transform`` (the entry's fitted input transform),
        ``search_transform`` (a final model's search's; the three empty where
        not given), ``n_train, n_test_runs, best_peer``; per metric of
        :data:`OVERALL_METRICS` its value on all test rows and ``_low``/``_high``
        interval bounds; per reference of
        :data:`REFERENCES` and metric of :data:`GOAL_METRICS` the paired
        difference ``<metric>_vs_<reference>`` (negative: better) with its
        bounds, and ``beats_<reference>`` (both differences' intervals below
        zero); ``coverage_ok`` (the coverage interval overlaps [0.92, 0.98])
        and ``meets_goal`` (a final model that beats all three references and
        has ``coverage_ok``).
    bootstraps : dict dataset -> RunBootstrap (for the per-run and calibration tables).
    """
    for name, frame, needed in (
        ("gp results", gp_results, ["dataset", "method", "model", "status", "n_train"]),
        ("peer results", peer_results, ["dataset", "model", "status", "n_train"]),
        ("gp predictions", gp_predictions, ["dataset", "method", "model", "run_id", "y"]),
        ("peer predictions", peer_predictions, ["dataset", "model", "run_id", "y"]),
    ):
        missing = [c for c in needed if c not in frame.columns]
        if missing:
            raise ValueError(f"overall table: {name} have no column(s) {missing}")
    blocks, bootstraps = [], {}
    for dataset in sorted(set(gp_results["dataset"]) | set(peer_results["dataset"])):
        gp_rows = gp_predictions[gp_predictions["dataset"] == dataset]
        peer_rows = peer_predictions[peer_predictions["dataset"] == dataset]
        entries = comparison_entries(gp_rows, peer_rows)
        boot = dataset_bootstrap(entries, intervals)
        kinds = dict(zip(entries["entry"], entries["kind"], strict=True))
        results = comparison_results(gp_results, peer_results, dataset)
        blocks.append(
            _dataset_block(
                dataset,
                boot,
                kinds,
                results["n_train"].to_dict(),
                results["status"].to_dict(),
            )
        )
        block = blocks[-1]
        if "noise" in results:  # a GP entry's residual model (run/white); empty for trees
            noise = results["noise"].fillna("").to_dict()
            block.insert(4, "noise", [noise.get(e, "") for e in block["entry"]])
        if "white_noise" in results:  # a GP entry's fitted white noise; NaN for trees
            white = results["white_noise"].astype(float).to_dict()
            block.insert(5, "white_noise", [white.get(e, np.nan) for e in block["entry"]])
        known = (transforms or {}).get(dataset, {})
        block.insert(4, "inputs", (inputs or {}).get(dataset, ""))
        for at, key in enumerate(("input_transform", "search_transform"), start=5):
            block.insert(at, key, [known.get(e, {}).get(key, "") for e in block["entry"]])
        bootstraps[dataset] = boot
    if not blocks:
        raise ValueError("overall table: no results given")
    return pd.concat(blocks, ignore_index=True), bootstraps


def comparison_results(gp_results: pd.DataFrame, peer_results: pd.DataFrame, dataset: str):
    """``status``, ``n_train`` of one dataset's entries, indexed by entry."""
    gp = gp_results[gp_results["dataset"] == dataset].sort_values("method", kind="stable")
    basic = gp[gp["model"] == "basic"].head(1).assign(entry="basic")
    final = gp[gp["model"] == "final"].assign(entry=lambda f: f["method"])
    peers = peer_results[peer_results["dataset"] == dataset].assign(entry=lambda f: f["model"])
    frame = pd.concat([basic, final, peers], ignore_index=True).set_index("entry")
    return frame[[c for c in ("status", "n_train", "noise", "white_noise") if c in frame.columns]]


def calibration_table(dataset: str, boot: RunBootstrap, kinds: Mapping[str, str]) -> pd.DataFrame:
    """Empirical coverage of the central predictive intervals at every nominal level.

    One row per (entry, nominal level of :data:`COVERAGE_LEVELS`): ``dataset,
    entry, kind, nominal, coverage, low, high`` (by-run bootstrap interval).
    """
    rows = []
    for entry, kind in kinds.items():
        intervals = boot.intervals(entry).set_index("metric")
        for level in boot.coverage_levels:
            r = intervals.loc[coverage_name(level)]
            rows.append(
                dict(
                    dataset=dataset,
                    entry=entry,
                    kind=kind,
                    nominal=level,
                    coverage=r["value"],
                    low=r["low"],
                    high=r["high"],
                )
            )
    return pd.DataFrame(rows)


def per_run_table(block: pd.DataFrame, boot: RunBootstrap, regimes: pd.DataFrame) -> pd.DataFrame:
    """Each test run's RMSE and 95 % coverage for the best final model, basic and the best peer.

    Parameters
    ----------
    block : the overall table's rows of one dataset.
    boot : that dataset's bootstrap (it holds the per-run sums).
    regimes : DataFrame with ``run_id`` and per-run descriptors (``rows``,
        ``<target>_std``, ``<column>_std``...) from :func:`wheelgp.evaluate.runs.run_regimes`.

    Returns
    -------
    DataFrame: ``run_id``, the regime columns, then ``rmse_<entry>`` and
    ``coverage95_<entry>`` for the best final model (lowest test RMSE), the
    basic model and the best peer; rows sorted by the best model's RMSE,
    worst first, so the runs that drive a result come first.
    """
    finals = block[block["kind"] == "final"].sort_values(["rmse", "entry"], na_position="last")
    entries = []
    if len(finals):
        entries.append(finals["entry"].iloc[0])
    entries.append("basic")
    peer = block["best_peer"].iloc[0] if len(block) else ""
    if peer:
        entries.append(peer)
    entries = [e for e in dict.fromkeys(entries) if e in boot.points]
    table = regimes.copy()
    table["run_id"] = table["run_id"].astype(str)
    for entry in entries:
        runs = boot.per_run(entry)[["run_id", "rmse", "coverage95"]].rename(
            columns={"rmse": f"rmse_{entry}", "coverage95": f"coverage95_{entry}"}
        )
        table = table.merge(runs, on="run_id", how="right", validate="one_to_one")
    if entries:
        table = table.sort_values([f"rmse_{entries[0]}", "run_id"], ascending=[False, True])
    return table.reset_index(drop=True)


def dataset_verdict(block: pd.DataFrame, unit: str = "run") -> str:
    """One honest line per dataset, computed from the intervals of the overall table.

    ``unit`` is what the bootstrap resamples: ``run`` (run files), ``group`` or ``row``
    (a table with or without a group column).
    """
    finals = block[block["kind"] == "final"]
    peer = block["best_peer"].iloc[0] if len(block) else ""
    n = int(block["n_test_runs"].iloc[0]) if len(block) else 0
    runs = f"{n} test {unit}s"
    if n < 2:
        return (
            f"{n} test {unit}: no interval, no claim (a by-{unit} bootstrap needs two {unit}s"
            " or more)."
        )
    meeting = finals[finals["meets_goal"]]
    if len(meeting):
        return (
            f"{', '.join(meeting['entry'])} meet(s) the goal: lower RMSE and NLPD than basic, "
            f"{SE_ARD_PEER} and the best peer ({peer}) with every 95 % interval of the difference "
            f"below zero, and a coverage interval overlapping [{COVERAGE_TARGET[0]}, "
            f"{COVERAGE_TARGET[1]}] ({runs})."
        )
    if finals.empty or finals["rmse"].isna().all():
        return "No final model was scored."
    best = finals.sort_values(["rmse", "entry"]).iloc[0]
    parts = []
    for name in REFERENCES:
        reference = {"best_peer": f"the best peer {peer}"}.get(name, name)
        if name == "best_peer" and peer == SE_ARD_PEER:
            continue  # the same comparison as the line before
        diffs = []
        for metric in GOAL_METRICS:
            column = f"{metric}_vs_{name}"
            low, high = best[f"{column}_low"], best[f"{column}_high"]
            word = "lower" if high < 0 else "higher" if low > 0 else "not resolved"
            diffs.append(f"{metric.upper()} {format_interval(best[column], low, high)} {word}")
        verb = "beats" if best[f"beats_{name}"] else "does not beat"
        also = " (also the best peer)" if name == "se_ard" and peer == SE_ARD_PEER else ""
        parts.append(f"{verb} {reference}{also}: {', '.join(diffs)}")
    coverage = format_interval(best["coverage95"], best["coverage95_low"], best["coverage95_high"])
    calibrated = "overlaps" if best["coverage_ok"] else "misses"
    return (
        f"No final model meets the goal ({runs}). Lowest test RMSE: {best['entry']}, "
        f"which {'; '.join(parts)}; its 95 % coverage {coverage} {calibrated} "
        f"[{COVERAGE_TARGET[0]}, {COVERAGE_TARGET[1]}]."
    )


def _formatted(block: pd.DataFrame, metrics, suffix="", fmt=".3g") -> pd.DataFrame:
    out = pd.DataFrame({"entry": block["entry"], "kind": block["kind"]})
    for metric in metrics:
        column = f"{metric}{suffix}"
        out[column] = interval_cells(block, column, fmt)
    return out


def overall_markdown(
    table: pd.DataFrame,
    labels: Mapping[str, str] | None = None,
    level=0.95,
    repeat: int | None = None,
    units: Mapping[str, str] | None = None,
):
    """The overall table as a page: per dataset a verdict, metrics and paired differences.

    ``units`` maps a dataset to what its bootstrap resamples (``run``, ``group``, ``row``).
    """
    from wheelgp.io import markdown_table

    labels = dict(labels or {})
    units = dict(units or {})
    split = "" if repeat is None else f" (split repeat {repeat})"
    lines = [
        f"# Test-set comparison: final GP models, the basic GP and the peers{split}",
        "",
        f"Every value is on all test rows; brackets hold its {level:.0%} by-run bootstrap "
        "interval (whole test runs resampled). A difference is model minus reference "
        "(negative: better), resampled on the same runs; a model *beats* a reference only "
        "when the interval of the difference lies below zero. The best peer is the peer with "
        f"the lowest test RMSE (the strongest opponent). Meets goal: beats basic, {SE_ARD_PEER} "
        "and the best peer on RMSE and NLPD, and the 95 % coverage interval overlaps "
        f"[{COVERAGE_TARGET[0]}, {COVERAGE_TARGET[1]}]. white_noise: a GP's fitted "
        "white-noise variance over the target's (near 1e-5 the GP threads its training "
        "rows, the noise collapse of rows that come in runs).",
        "",
    ]
    for dataset, block in table.groupby("dataset", sort=True):
        lines += [f"## {labels.get(dataset, dataset)}", ""]
        if "inputs" in block and block["inputs"].iloc[0]:
            lines += [f"**Inputs:** {block['inputs'].iloc[0]}.", ""]
        lines += [f"**Verdict:** {dataset_verdict(block, units.get(dataset, 'run'))}", ""]
        metrics = _formatted(block, OVERALL_METRICS)
        metrics.insert(2, "n_train", block["n_train"].to_numpy())
        if "input_transform" in block and block["input_transform"].astype(bool).any():
            transform = [
                f"{t} (search: {s})" if s and s != t else t
                for t, s in zip(block["input_transform"], block["search_transform"], strict=True)
            ]
            metrics.insert(3, "input_transform", transform)
        if "white_noise" in block and block["white_noise"].notna().any():
            white = [f"{v:.2g}" if np.isfinite(v) else "" for v in block["white_noise"]]
            metrics.insert(3, "white_noise", white)
        if "noise" in block and block["noise"].astype(bool).any():
            metrics.insert(3, "noise", block["noise"].to_numpy())
        lines += [markdown_table(metrics)]
        diffs = _formatted(block, [f"{m}_vs_{r}" for r in REFERENCES for m in GOAL_METRICS])
        lines += [f"Best peer: {block['best_peer'].iloc[0] or 'none'}.", ""]
        diffs["coverage_ok"] = block["coverage_ok"].to_numpy()
        diffs["meets_goal"] = block["meets_goal"].to_numpy()
        lines += [markdown_table(diffs)]
    return "\n".join(lines)


def repeats_summary(
    tables: Mapping[int, pd.DataFrame], metrics: Sequence[str] = SUMMARY_METRICS
) -> pd.DataFrame:
    """Mean and spread over split repeats of every row of the per-repeat overall tables.

    Parameters
    ----------
    tables : mapping ``repeat -> DataFrame`` from :func:`overall_table`, one per split repeat.
    metrics : the columns to aggregate.

    Returns
    -------
    DataFrame, one row per (dataset, entry) in the order of their first appearance
    (repeats in ascending order): ``dataset, entry, kind, repeats`` (how many repeats
    have the row), then ``<metric>_mean`` and ``<metric>_std`` per metric (the sample
    standard deviation over repeats, ddof=1: NaN with a single repeat; also for the
    columns of :data:`OPTIONAL_SUMMARY` every table has), and
    ``meets_goal_repeats``, in how many repeats the row met the goal (and, where the
    tables have them, ``beats_basic_repeats``, ``beats_se_ard_repeats``,
    ``beats_best_peer_repeats`` and ``coverage_ok_repeats``: in how many repeats the
    interval of the difference lay below zero, or the coverage interval overlapped the target).
    """
    if not tables:
        raise ValueError("repeats summary: no per-repeat tables given")
    frames = []
    for repeat in sorted(tables):
        frame = tables[repeat]
        missing = [
            c for c in ("dataset", "entry", "kind", "meets_goal", *metrics) if c not in frame
        ]
        if missing:
            raise ValueError(f"repeats summary: repeat {repeat}'s table has no column(s) {missing}")
        frames.append(frame.assign(repeat=repeat))
    every = pd.concat(frames, ignore_index=True)
    keys = ["dataset", "entry", "kind"]
    grouped = every.groupby(keys, sort=False)
    summary = grouped["repeat"].nunique().rename("repeats").reset_index()
    optional = [c for c in OPTIONAL_SUMMARY if all(c in f for f in frames) and c not in metrics]
    for metric in (*metrics, *optional):
        values = grouped[metric]
        summary[f"{metric}_mean"] = values.mean().to_numpy(dtype=float)
        summary[f"{metric}_std"] = values.std(ddof=1).to_numpy(dtype=float)
    summary["meets_goal_repeats"] = grouped["meets_goal"].sum().to_numpy().astype("int64")
    for column in COUNTED_FLAGS:
        if column in every:
            summary[f"{column}_repeats"] = grouped[column].sum().to_numpy().astype("int64")
    summary["repeats"] = summary["repeats"].astype("int64")
    return summary


def repeats_verdicts(
    tables: Mapping[int, pd.DataFrame], units: Mapping[str, str] | None = None
) -> pd.DataFrame:
    """``dataset, repeat, verdict``: each split repeat's one-line verdict per dataset.

    ``tables`` maps each repeat to its :func:`overall_table`; the verdicts are
    :func:`dataset_verdict` of each dataset's rows (``units``: what each dataset's
    bootstrap resamples, ``run`` by default), so the summary over repeats says in words
    what every split's intervals allowed.
    """
    units = dict(units or {})
    rows = []
    for repeat in sorted(tables):
        for dataset, block in tables[repeat].groupby("dataset", sort=True):
            verdict = dataset_verdict(block, units.get(dataset, "run"))
            rows.append(dict(dataset=dataset, repeat=repeat, verdict=verdict))
    return pd.DataFrame(rows, columns=["dataset", "repeat", "verdict"])


#: Verdict words of a pooled or per-split difference (lower-is-better metrics).
VERDICT_WORDS = ("better", "worse", "level")


def difference_word(low: float, high: float) -> str:
    """``better`` (interval below zero), ``worse`` (above zero), ``level`` (holds zero);
    ``n/a`` without an interval."""
    if not (np.isfinite(low) and np.isfinite(high)):
        return "n/a"
    return "better" if high < 0 else "worse" if low > 0 else "level"


def pooled_best_peer(tables: Mapping[int, pd.DataFrame], dataset: str) -> str | None:
    """The peer with the lowest mean test RMSE over the repeats that all have it.

    The pooled comparisons need one reference for every split; a split's own
    best peer (:func:`best_peer`) can differ from split to split.
    """
    rows = pd.concat(
        [t[(t["dataset"] == dataset) & (t["kind"] == "peer")] for t in tables.values()],
        ignore_index=True,
    )
    if rows.empty:
        return None
    counts = rows.groupby("entry")["rmse"].count()
    everywhere = counts[counts == len(tables)].index
    means = rows[rows["entry"].isin(everywhere)].groupby("entry")["rmse"].mean().dropna()
    if means.empty:
        return None
    return min(means.index, key=lambda p: (means[p], p))


def pooled_table(
    tables: Mapping[int, pd.DataFrame],
    bootstraps: Mapping[int, Mapping[str, RunBootstrap]],
    split: str = "test",
    metrics: Sequence[str] = GOAL_METRICS,
    peers: Mapping[str, str | None] | None = None,
) -> pd.DataFrame:
    """Every comparison of the overall tables pooled over split repeats.

    Parameters
    ----------
    tables : mapping repeat -> :func:`overall_table` of that repeat (its entries,
        kinds and peers).
    bootstraps : mapping repeat -> {dataset: RunBootstrap} of the runs to score
        (the test runs the tables were computed on, or the validation runs).
    split : the label of the scored runs (``test``, ``validation``).
    metrics : the lower-is-better metrics compared.
    peers : dataset -> the ``best_peer`` reference (default :func:`pooled_best_peer`;
        pass the test choice when scoring validation runs).

    Returns
    -------
    DataFrame, one row per (dataset, entry, reference of :data:`REFERENCES`) that
    every repeat's bootstrap holds, an entry never against itself: ``dataset,
    split, entry, kind, reference, reference_entry, repeats``, per metric the
    pooled difference ``<metric>`` (mean over repeats of the paired difference
    entry minus reference, :func:`wheelgp.evaluate.intervals.pooled_difference`)
    with ``<metric>_low``/``<metric>_high``, ``<metric>_verdict`` (better / worse /
    level, ``n/a`` without an interval) and ``<metric>_splits`` (how many splits
    on their own found it better, worse and level, and without an interval where
    any has none, e.g. ``0 better, 1 worse, 4 level``).
    """
    from wheelgp.evaluate.intervals import pooled_difference

    repeats = sorted(tables)
    if not repeats:
        raise ValueError("pooled table: no per-repeat tables given")
    rows = []
    datasets = sorted(set().union(*(set(tables[r]["dataset"]) for r in repeats)))
    for dataset in datasets:
        boots = [bootstraps.get(r, {}).get(dataset) for r in repeats]
        if any(b is None for b in boots):
            continue
        first = tables[repeats[0]]
        block = first[first["dataset"] == dataset]
        kinds = dict(zip(block["entry"], block["kind"], strict=True))
        peer = pooled_best_peer(tables, dataset) if peers is None else peers.get(dataset)
        references = {"basic": "basic", "se_ard": SE_ARD_PEER, "best_peer": peer}
        for entry, kind in kinds.items():
            if not all(entry in b.run_sums for b in boots):
                continue
            for name, reference in references.items():
                if reference is None or reference == entry:
                    continue
                if not all(reference in b.run_sums for b in boots):
                    continue
                row = dict(
                    dataset=dataset,
                    split=split,
                    entry=entry,
                    kind=kind,
                    reference=name,
                    reference_entry=reference,
                    repeats=len(boots),
                )
                pooled = pooled_difference(boots, entry, reference).set_index("metric")
                single = [b.difference(entry, reference).set_index("metric") for b in boots]
                for metric in metrics:
                    p = pooled.loc[metric]
                    row[metric], row[f"{metric}_low"], row[f"{metric}_high"] = (
                        p["value"],
                        p["low"],
                        p["high"],
                    )
                    row[f"{metric}_verdict"] = difference_word(p["low"], p["high"])
                    words = [
                        difference_word(s.loc[metric, "low"], s.loc[metric, "high"]) for s in single
                    ]
                    counted = [*VERDICT_WORDS, *(["n/a"] if "n/a" in words else [])]
                    row[f"{metric}_splits"] = ", ".join(f"{words.count(w)} {w}" for w in counted)
                rows.append(row)
    columns = ["dataset", "split", "entry", "kind", "reference", "reference_entry", "repeats"]
    for metric in metrics:
        columns += [
            metric,
            f"{metric}_low",
            f"{metric}_high",
            f"{metric}_verdict",
            f"{metric}_splits",
        ]
    return pd.DataFrame(rows, columns=columns)


def pooled_markdown(
    pooled: pd.DataFrame,
    labels: Mapping[str, str] | None = None,
    kinds=("final", "basic"),
    units: Mapping[str, str] | None = None,
) -> str:
    """The pooled comparisons of :func:`pooled_table` as page sections, one per dataset.

    Rows of ``kinds`` only (the peers' own comparisons are in the table files);
    each cell is the pooled difference with its interval, its verdict, and the
    per-split verdicts beside it. ``units``: what each dataset's split holds out
    (``run`` by default; a table's ``group`` or ``row``).
    """
    from wheelgp.io import markdown_table

    labels = dict(labels or {})
    units = dict(units or {})
    lines = []
    metrics = [m for m in GOAL_METRICS if m in pooled]
    shown = pooled[pooled["kind"].isin(kinds)]
    # the best peer that is se_ard: the same comparison as the se_ard row
    shown = shown[
        ~((shown["reference"] == "best_peer") & (shown["reference_entry"] == SE_ARD_PEER))
    ]
    for (dataset, split), block in shown.groupby(["dataset", "split"], sort=True):
        repeats = int(block["repeats"].iloc[0])
        lines += [
            f"**{labels.get(dataset, dataset)}**, pooled over {repeats} split(s),"
            f" {split} {units.get(dataset, 'run')}s "
            "(difference: model minus reference, mean over the splits; negative: better):",
            "",
        ]
        display = pd.DataFrame(
            {
                "entry": block["entry"].to_numpy(),
                "reference": [
                    r if r == e else f"{r} ({e})"
                    for r, e in zip(block["reference"], block["reference_entry"], strict=True)
                ],
            }
        )
        for metric in metrics:
            cells = interval_cells(block, metric)
            display[f"{metric.upper()} pooled"] = [
                f"{c} {v}" for c, v in zip(cells, block[f"{metric}_verdict"], strict=True)
            ]
            display[f"{metric.upper()} per split"] = block[f"{metric}_splits"].to_numpy()
        lines += [markdown_table(display)]
        unit = units.get(dataset, "run")
        lines += [f"Pooled verdict ({split} {unit}s): {pooled_verdict(block)}", ""]
    return "\n".join(lines)


def pooled_verdict(block: pd.DataFrame) -> str:
    """One line on the final models of one dataset against ``se_ard``, from the pooled intervals."""
    finals = block[(block["kind"] == "final") & (block["reference"] == "se_ard")]
    if finals.empty:
        return f"no final model compared with {SE_ARD_PEER}."
    parts = []
    for metric in (m for m in GOAL_METRICS if f"{m}_verdict" in finals):
        words = dict(zip(finals["entry"], finals[f"{metric}_verdict"], strict=True))
        said = []
        for word in ("better", "worse"):
            names = [e for e, w in words.items() if w == word]
            if names:
                said.append(f"{word} for {', '.join(names)}")
        level = sum(w == "level" for w in words.values())
        if level:
            said.append(f"level for {level} of {len(words)}")
        parts.append(f"{metric.upper()} {'; '.join(said) or 'no interval'}")
    return f"final models against {SE_ARD_PEER}: " + "; ".join(parts) + "."


#: The column of a prediction table that says which runs a row scores (test when absent).
SPLIT_COLUMN = "split"


def predictions_of_split(predictions: pd.DataFrame, split: str) -> pd.DataFrame:
    """The rows of a prediction table that score ``split``'s runs, without the split column.

    A table without a :data:`SPLIT_COLUMN` holds test predictions only (what the
    evaluation stage writes); one with it may also hold validation rows.
    """
    if SPLIT_COLUMN not in predictions:
        return predictions if split == "test" else predictions.iloc[:0]
    rows = predictions[predictions[SPLIT_COLUMN] == split]
    return rows.drop(columns=SPLIT_COLUMN).reset_index(drop=True)


def split_bootstraps(
    gp_predictions: pd.DataFrame,
    peer_predictions: pd.DataFrame,
    intervals: Mapping | None = None,
) -> dict[str, RunBootstrap]:
    """Per dataset the by-run bootstrap of one split's predictions (entries as the overall table).

    For the runs of a split other than the one :func:`overall_table` scores (the
    validation runs); a dataset without GP predictions of these runs is left out.
    """
    out = {}
    for dataset in sorted(set(gp_predictions["dataset"])):
        gp_rows = gp_predictions[gp_predictions["dataset"] == dataset]
        peer_rows = peer_predictions[peer_predictions["dataset"] == dataset]
        out[dataset] = dataset_bootstrap(comparison_entries(gp_rows, peer_rows), intervals)
    return out
