"""Derived inputs: slip, a short history within each run, and the terrain under the wheel.

Traction is a function of slip and of the soil's loading history (Bekker-Wong,
Janosi-Hanamoto), and the terrain under the contact patch tilts the force; the
instantaneous kinematic columns carry these only implicitly. This module turns
the ingest tables (18 kinematic columns + the 64 x 64 height map of every row)
into extra input columns. docs/derived_inputs.md states every formula.

No leakage by construction: :func:`derive_inputs` drops the target and the
leak columns *before* anything is computed, so no derived value can depend on
them (tests/test_features_derived.py perturbs them to prove it). Every history
feature looks backwards only, and never across a run boundary.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from wheelgp.contract import (
    HEIGHT_MAP_EXTENT_M,
    HEIGHT_MAP_LIST_COLUMN,
    HEIGHT_MAP_SIDE,
    HEIGHT_MAP_SIZE,
    RUN_ID,
    STEP,
)

#: Defaults of ``features.derived`` (per dataset: ``datasets.<name>.derived`` on top).
#:
#: ``enabled``
#:     ``False`` gives the thesis's inputs: the derive table is the ingest table.
#: ``wheel_radius``, ``wheel_width``
#:     metres; the simulated testbed's wheel (0.125 m, 0.10 m).
#: ``slip``
#:     add ``slip``, the longitudinal slip ratio (needs ``velocity_x`` and
#:     ``angular_velocity_y``).
#: ``slip_speed_floor``
#:     m/s; below this speed the slip's denominator is held at the floor, so
#:     slip goes to 0 continuously at standstill instead of jumping to +-1.
#: ``relaxation_length``
#:     metres; add ``slip_relaxed``, the slip seen through a first-order
#:     relaxation-length model (the soil's shear memory, see
#:     :func:`relaxed_slip`); ``null`` leaves it out. A list gives
#:     alternatives (below).
#: ``shear_unloading``
#:     how many times faster the stored shear is released than it is built
#:     up (1: symmetric; soil unloads stiffly, so a reversal of the slip
#:     velocity releases it within a fraction of the relaxation length). A
#:     list gives alternatives. With more than one (relaxation length,
#:     unloading) pair, one column per pair is derived,
#:     ``slip_relaxed_<sigma in mm>mm_u<unloading>``, the first pair being the
#:     reference, and the feature filter keeps one of them, chosen by
#:     cross-validation on the training runs
#:     (:func:`wheelgp.features.select.choose_alternatives`).
#: ``mobilised_slip``
#:     also offer, per relaxation length, ``slip_mobilised_<mm>mm``: the
#:     shear's direction follows the slip at once and only its magnitude
#:     remembers (Janosi-Hanamoto as in SCM, see :func:`mobilised_slip`), as
#:     another alternative of the same group.
#: ``slip_direction_scale``
#:     the slip over which ``slip_mobilised`` turns its direction
#:     (``tanh(s / scale)``), 0.05.
#: ``time_step``
#:     seconds between two rows of a run (the contract's 300 Hz).
#: ``history``
#:     ``columns`` (input or derived columns), ``lags`` (steps back) and
#:     ``windows`` (trailing means over that many steps); one column per
#:     (column, lag) and (column, window).
#: ``terrain``
#:     which of :data:`TERRAIN_COLUMNS` to add (``true``: all six, ``false``
#:     or ``[]``: none): height, slopes along/across travel and roughness of
#:     the surface under the contact patch, and the rise and roughness just
#:     ahead of it (needs height maps). Off by default: on the default
#:     study's validation runs they did not help a GP on 600 rows
#:     (docs/derived_inputs.md, "Which inputs by default").
#: ``contact_half_length``, ``ahead_length``
#:     metres: the patch under the wheel is ``|x| <= contact_half_length``
#:     (``|y| <= wheel_width / 2``), the patch ahead the next ``ahead_length``.
#: ``sinkage``
#:     add ``sinkage``: the surface height under the wheel minus the rim's
#:     lowest point (needs height maps and ``coordinate_z``; off by default,
#:     as ``terrain``).
DEFAULT_DERIVED_SETTINGS: dict = {
    "enabled": True,
    "wheel_radius": 0.125,
    "wheel_width": 0.10,
    "slip": True,
    "slip_speed_floor": 0.01,
    "relaxation_length": [0.05, 0.02],
    "shear_unloading": [1, 10],
    "mobilised_slip": True,
    "slip_direction_scale": 0.05,
    "time_step": 1 / 300,
    "history": {"columns": ["slip"], "lags": [], "windows": [30]},
    "terrain": [],
    "contact_half_length": 0.025,
    "ahead_length": 0.05,
    "sinkage": False,
}

#: Columns the terrain step adds, in order.
TERRAIN_COLUMNS = (
    "terrain_height",
    "terrain_slope_x",
    "terrain_slope_y",
    "terrain_roughness",
    "terrain_rise_ahead",
    "terrain_roughness_ahead",
)
SLIP_INPUTS = ("velocity_x", "angular_velocity_y")


class DerivedError(ValueError):
    """A derived-inputs problem; the message names the config key or column."""


def resolve_derived_settings(*layers: Mapping | None, where: str = "features.derived") -> dict:
    """The defaults with each of ``layers`` merged on top (later wins), checked."""
    settings = copy.deepcopy(DEFAULT_DERIVED_SETTINGS)
    for layer in layers:
        for key, value in (layer or {}).items():
            if key not in settings:
                known = ", ".join(sorted(settings))
                raise DerivedError(f"config: unknown key '{where}.{key}' (allowed here: {known})")
            if key == "history":
                unknown = sorted(set(value) - set(settings["history"]))
                if unknown:
                    raise DerivedError(
                        f"config: unknown key '{where}.history.{unknown[0]}'"
                        " (allowed here: columns, lags, windows)"
                    )
                settings["history"] = {**settings["history"], **copy.deepcopy(value)}
            else:
                settings[key] = copy.deepcopy(value)
    if settings["relaxation_length"] is not None:
        _check_numbers(settings, "relaxation_length", lambda v: v > 0, "> 0", where)
    _check_numbers(settings, "shear_unloading", lambda v: v >= 1, ">= 1", where)
    for key in (
        "wheel_radius",
        "wheel_width",
        "slip_speed_floor",
        "contact_half_length",
        "time_step",
        "slip_direction_scale",
    ):
        if not settings[key] > 0:
            raise DerivedError(f"config: {where}.{key} must be > 0, got {settings[key]!r}")
    if not settings["ahead_length"] >= 0:
        raise DerivedError(f"config: {where}.ahead_length must be >= 0")
    terrain = settings["terrain"]
    if terrain is True:
        settings["terrain"] = list(TERRAIN_COLUMNS)
    elif terrain is False:
        settings["terrain"] = []
    else:
        unknown = [c for c in terrain if c not in TERRAIN_COLUMNS]
        if unknown:
            raise DerivedError(
                f"config: {where}.terrain names {unknown[0]!r}"
                f" (known: {', '.join(TERRAIN_COLUMNS)})"
            )
    for key in ("lags", "windows"):
        for value in settings["history"][key]:
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise DerivedError(
                    f"config: {where}.history.{key} must hold integers >= 1, got {value!r}"
                )
    return settings


def _check_numbers(settings: dict, key: str, ok, what: str, where: str) -> None:
    """``settings[key]`` is a number satisfying ``ok``, or a non-empty list of them."""
    value = settings[key]
    values = value if isinstance(value, list) else [value]
    numbers = [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)]
    if not values or len(numbers) < len(values) or not all(ok(v) for v in numbers):
        raise DerivedError(
            f"config: {where}.{key} must be a number {what} or a list of them, got {value!r}"
        )


def shear_memory_variants(settings: Mapping) -> dict[str, dict]:
    """The shear-memory slips to derive, reference first: ``{column: {model, length, ...}}``.

    ``model`` is ``relaxed`` (:func:`relaxed_slip`, one per relaxation length x
    unloading) or ``mobilised`` (:func:`mobilised_slip`, one per relaxation
    length, with ``mobilised_slip``). One variant in all gives the column
    ``slip_relaxed``; several give ``slip_relaxed_<mm>mm_u<u>`` and
    ``slip_mobilised_<mm>mm`` (the filter keeps one). No relaxation length: none.
    """
    if settings["relaxation_length"] is None:
        return {}
    lengths, ratios = (
        list(dict.fromkeys(float(x) for x in (v if isinstance(v, list) else [v])))
        for v in (settings["relaxation_length"], settings["shear_unloading"])
    )
    variants = {
        f"slip_relaxed_{length * 1000:g}mm_u{u:g}": {
            "model": "relaxed",
            "length": length,
            "unloading": u,
        }
        for length in lengths
        for u in ratios
    }
    if settings["mobilised_slip"]:
        variants.update(
            {
                f"slip_mobilised_{length * 1000:g}mm": {"model": "mobilised", "length": length}
                for length in lengths
            }
        )
    if len(variants) == 1:
        return {"slip_relaxed": next(iter(variants.values()))}
    return variants


def alternative_columns(settings: Mapping) -> dict[str, list[str]]:
    """Groups of derived columns of which the feature filter keeps one, reference first."""
    if not (settings["enabled"] and settings["slip"]):
        return {}
    variants = list(shear_memory_variants(settings))
    return {"shear_memory": variants} if len(variants) > 1 else {}


def slip_ratio(
    omega: np.ndarray, velocity_x: np.ndarray, radius: float, speed_floor: float = 0.01
) -> np.ndarray:
    """Longitudinal slip ratio, driving and braking, defined at standstill.

    .. math:: s = \\operatorname{clip}\\left(\\frac{\\omega r - v_x}
              {\\max(|\\omega r|, |v_x|, v_0)}, -1, 1\\right)

    For ``omega * r >= v_x >= 0`` (driving) this is ``(omega r - v) / (omega r)``
    in [0, 1]; for ``v_x > omega * r >= 0`` (braking, skid) it is
    ``(omega r - v) / v`` in [-1, 0). The floor ``v_0`` keeps the ratio finite
    and continuous as both speeds go to 0 (it tends to 0 there); the clip
    bounds it when the wheel slides against its rotation.
    """
    rim = np.asarray(omega, dtype=float) * radius
    v = np.asarray(velocity_x, dtype=float)
    scale = np.maximum(np.maximum(np.abs(rim), np.abs(v)), speed_floor)
    return np.clip((rim - v) / scale, -1.0, 1.0)


def relaxed_slip(
    omega: np.ndarray,
    velocity_x: np.ndarray,
    starts: np.ndarray,
    radius: float,
    relaxation_length: float,
    time_step: float,
    speed_floor: float = 0.01,
    unloading: float = 1.0,
) -> np.ndarray:
    r"""Slip through a relaxation-length model: the shear the soil has built up.

    .. math:: \sigma \, \dot{s}' = u \, (\omega r - v_x) - s' \max(|\omega r|, |v_x|, v_0)

    integrated implicitly (backward Euler, stable at any step) within each run,
    with ``u = 1`` while the slip velocity builds the stored shear up (same
    sign as ``s'``) and ``u = unloading`` while it releases it. In steady
    rolling ``s'`` equals :func:`slip_ratio`; after a change of speed it
    follows within about ``sigma`` metres of travel, as the shear displacement
    under the contact patch does (Janosi-Hanamoto's ``j`` grows with the slip
    distance, so traction lags slip); a reversal releases it within about
    ``sigma / unloading``. Each run starts at its first row's slip, i.e. in
    steady state. The result is clipped to [-1, 1].
    """
    drive, decay, steady = _relaxation(
        omega, velocity_x, radius, relaxation_length, time_step, speed_floor
    )
    return _first_order(drive, decay, steady, starts, unloading)


def mobilised_slip(
    omega: np.ndarray,
    velocity_x: np.ndarray,
    starts: np.ndarray,
    radius: float,
    relaxation_length: float,
    time_step: float,
    speed_floor: float = 0.01,
    direction_scale: float = 0.05,
) -> np.ndarray:
    r"""Slip whose direction is instantaneous and whose magnitude remembers: SCM's shear state.

    .. math:: \sigma \, \dot{m} = |\omega r - v_x| - m \max(|\omega r|, |v_x|, v_0),
              \qquad s_m = \tanh(s / s_0) \, m

    In the Soil Contact Model (Krenn & Hirzinger; Chrono's ``SCMTerrain``)
    every soil node under the wheel accumulates the *magnitude* of its slip
    displacement, and the shear stress points against the current slip
    velocity: after a reversal the soil is at once mobilised the other way.
    So ``m``, the slip's magnitude relaxed over ``sigma`` metres of travel
    (steady rolling: ``|s|``), carries the memory, and the sign comes from the
    current slip ``s``, turned smoothly over ``s_0 = direction_scale``.
    Integrated like :func:`relaxed_slip`, clipped to [-1, 1].
    """
    drive, decay, steady = _relaxation(
        omega, velocity_x, radius, relaxation_length, time_step, speed_floor
    )
    magnitude = _first_order(np.abs(drive), decay, np.abs(steady), starts)
    return np.clip(np.tanh(steady / direction_scale) * magnitude, -1.0, 1.0)


def _relaxation(omega, velocity_x, radius, relaxation_length, time_step, speed_floor):
    """The backward-Euler step of a relaxation over ``relaxation_length`` of travel.

    Returns ``(drive, decay, steady)``: the slip velocity times ``dt / sigma``,
    ``1 + dt / sigma * max(|omega r|, |v_x|, v_0)`` and the steady (instant) slip.
    """
    rim = np.asarray(omega, dtype=float) * radius
    v = np.asarray(velocity_x, dtype=float)
    rate = time_step / relaxation_length
    decay = 1.0 + rate * np.maximum(np.maximum(np.abs(rim), np.abs(v)), speed_floor)
    return rate * (rim - v), decay, slip_ratio(omega, velocity_x, radius, speed_floor)


def _first_order(
    drive: np.ndarray,
    decay: np.ndarray,
    initial: np.ndarray,
    starts: np.ndarray,
    unloading: float = 1.0,
) -> np.ndarray:
    """Backward Euler of ``x_i = (x_{i-1} + drive_i) / decay_i`` per run, clipped to [-1, 1].

    Each run starts at ``initial`` of its first row; ``drive`` against the
    state's sign is scaled by ``unloading``.
    """
    drive = np.asarray(drive, dtype=float)
    decay = np.asarray(decay, dtype=float)
    starts = np.asarray(starts, dtype=np.int64)
    lengths = np.diff(np.r_[starts, len(drive)])
    if len(starts) >= 16:  # many runs: one step of every run at a time
        return np.clip(
            _first_order_across_runs(drive, decay, initial, starts, lengths, unloading), -1.0, 1.0
        )
    # few (long) runs: the recursion on Python floats, the same IEEE operations
    drive_, decay_ = drive.tolist(), decay.tolist()
    initial_ = np.asarray(initial, dtype=float).tolist()
    out = [0.0] * len(drive_)
    for first, length in zip(starts.tolist(), lengths.tolist(), strict=True):
        state = initial_[first]
        out[first] = state
        for i in range(first + 1, first + length):
            d = drive_[i]
            push = d * unloading if d * state < 0 else d
            state = (state + push) / decay_[i]
            out[i] = state
    return np.clip(np.asarray(out, dtype=float), -1.0, 1.0)


def _first_order_across_runs(drive, decay, initial, starts, lengths, unloading):
    """:func:`_first_order`'s recursion (before the clip) stepping every run at once:
    the same operations on each element, so the same numbers."""
    out = np.empty_like(drive)
    state = np.asarray(initial, dtype=float)[starts]
    out[starts] = state
    order = np.argsort(-lengths, kind="stable")  # the runs still going at step t lead
    starts, lengths = starts[order], lengths[order]
    state = state[order]
    active = len(starts)
    for t in range(1, int(lengths.max(initial=0))):
        while lengths[active - 1] <= t:
            active -= 1
        rows = starts[:active] + t
        d = drive[rows]
        now = state[:active]
        push = np.where(d * now < 0, d * unloading, d)
        now += push
        now /= decay[rows]
        out[rows] = now
    return out


def run_starts(frame: pd.DataFrame) -> np.ndarray:
    """Start index of every run in a frame sorted by (run_id, step)."""
    ids = frame[RUN_ID].to_numpy()
    return np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])


def lagged(values: np.ndarray, starts: np.ndarray, lag: int) -> np.ndarray:
    """``values`` ``lag`` steps earlier within each run; the first ``lag`` steps hold its first.

    ``starts`` are the run start indices of the row order (sorted by run, step).
    Holding the first value treats the time before the recording as the state
    the run starts in, which is exact for runs that start settled.
    """
    out = np.empty_like(values, dtype=float)
    bounds = np.r_[starts, len(values)]
    for first, stop in zip(bounds[:-1], bounds[1:], strict=True):
        run = values[first:stop]
        shift = min(lag, len(run))
        out[first : first + shift] = run[0]
        out[first + shift : stop] = run[: len(run) - shift]
    return out


def trailing_mean(values: np.ndarray, starts: np.ndarray, window: int) -> np.ndarray:
    """Mean over the last ``window`` steps of each run, this one included.

    The first ``window - 1`` steps of a run average the steps recorded so far
    (an expanding mean), so no value is borrowed from before the run.
    """
    out = np.empty_like(values, dtype=float)
    values = np.asarray(values, dtype=float)
    bounds = np.r_[starts, len(values)].astype(np.int64)
    cumsum = np.zeros(int(np.diff(bounds).max(initial=0)) + 1)
    bounds = bounds.tolist()
    for first, stop in zip(bounds[:-1], bounds[1:], strict=True):
        n = stop - first
        np.cumsum(values[first:stop], out=cumsum[1 : n + 1])  # cumsum[0] stays 0
        upper = np.arange(1, n + 1)
        lower = np.maximum(upper - window, 0)
        out[first:stop] = (cumsum[upper] - cumsum[lower]) / (upper - lower)
    return out


def _patch_weights(
    rows: np.ndarray, cols: np.ndarray, spacing: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Index arrays of a rectangular patch and its centred x, y coordinates (m)."""
    rr, cc = np.meshgrid(rows, cols, indexing="ij")
    x = (rr - HEIGHT_MAP_SIDE // 2) * spacing
    y = (cc - (HEIGHT_MAP_SIDE - 1) / 2) * spacing
    flat = (rr * HEIGHT_MAP_SIDE + cc).ravel()
    return flat, (x - x.mean()).ravel(), (y - y.mean()).ravel(), x.ravel()


def _plane_fit(maps: np.ndarray, flat: np.ndarray, xc: np.ndarray, yc: np.ndarray):
    """Mean height, slopes dh/dx, dh/dy and RMS residual of a least-squares plane per row."""
    h = maps[:, flat].astype(float)
    mean = h.mean(axis=1)
    slope_x = (h @ xc) / (xc @ xc) if xc @ xc > 0 else np.zeros(len(h))
    slope_y = (h @ yc) / (yc @ yc) if yc @ yc > 0 else np.zeros(len(h))
    residual = h - mean[:, None] - slope_x[:, None] * xc - slope_y[:, None] * yc
    return mean, slope_x, slope_y, np.sqrt((residual**2).mean(axis=1))


def patch_indices(settings: Mapping, extent: float = HEIGHT_MAP_EXTENT_M) -> dict[str, tuple]:
    """Rows/columns of the height map under and ahead of the wheel.

    The map is a 64 x 64 window centred on the wheel: row ``i`` (x index,
    outer) lies at ``x = (i - 32) * spacing`` along +x, the direction in which
    a positive ``angular_velocity_y`` rolls the wheel; column ``j`` at
    ``y = (j - 31.5) * spacing``.
    """
    spacing = extent / HEIGHT_MAP_SIDE
    x = (np.arange(HEIGHT_MAP_SIDE) - HEIGHT_MAP_SIDE // 2) * spacing
    y = (np.arange(HEIGHT_MAP_SIDE) - (HEIGHT_MAP_SIDE - 1) / 2) * spacing
    half = settings["contact_half_length"]
    ahead = settings["ahead_length"]
    cols = np.flatnonzero(np.abs(y) <= settings["wheel_width"] / 2 + 1e-12)
    under = np.flatnonzero(np.abs(x) <= half + 1e-12)
    front = np.flatnonzero((x > half + 1e-12) & (x <= half + ahead + 1e-12))
    if len(cols) == 0 or len(under) == 0:
        raise DerivedError(
            "config: features.derived.wheel_width and contact_half_length must cover"
            f" at least one height-map node ({spacing * 1000:.2f} mm apart)"
        )
    return {
        "under": _patch_weights(under, cols, spacing),
        "ahead": _patch_weights(front, cols, spacing) if len(front) else None,
    }


def terrain_features(maps: np.ndarray, settings: Mapping) -> pd.DataFrame:
    """Terrain under and ahead of the contact patch, one row per height map.

    Parameters
    ----------
    maps : ndarray of shape (n, 4096)
        height maps, metres, x index outer, centred on the wheel.
    settings : resolved derived settings.

    Returns
    -------
    DataFrame with :data:`TERRAIN_COLUMNS`: mean height under the wheel, the
    least-squares slopes dh/dx (along travel) and dh/dy (across), the RMS
    deviation from that plane (roughness), and the mean height of the patch
    ahead minus the one under the wheel with its own roughness (0 when
    ``ahead_length`` is 0).
    """
    maps = np.asarray(maps)
    if maps.ndim != 2 or maps.shape[1] != HEIGHT_MAP_SIZE:
        raise DerivedError(f"derive: height maps must be (rows, {HEIGHT_MAP_SIZE})")
    patches = patch_indices(settings)
    height, slope_x, slope_y, rough = _plane_fit(maps, *patches["under"][:3])
    if patches["ahead"] is None:
        rise = rough_ahead = np.zeros(len(maps))
    else:
        ahead_mean, _, _, rough_ahead = _plane_fit(maps, *patches["ahead"][:3])
        rise = ahead_mean - height
    values = (height, slope_x, slope_y, rough, rise, rough_ahead)
    return pd.DataFrame(dict(zip(TERRAIN_COLUMNS, values, strict=True)))


def rim_clearance_height(maps: np.ndarray, settings: Mapping) -> np.ndarray:
    """Highest surface point under the wheel footprint, each node lowered by the rim's curvature.

    ``max_k [h(x_k, y) - (r - sqrt(r^2 - x_k^2))]`` over the patch under the
    wheel: the height at which a rigid rim resting on the surface would have
    its lowest point (the rigid-rim envelope of the surface).
    """
    flat, _, _, x = patch_indices(settings)["under"]
    r = settings["wheel_radius"]
    drop = r - np.sqrt(np.maximum(r**2 - x**2, 0.0))
    return (np.asarray(maps)[:, flat].astype(float) - drop).max(axis=1)


def read_height_maps(path, batch_rows: int = 4096):
    """Yield ``(run_id, step, maps)`` batches of an ingest height-map Parquet file."""
    source = pq.ParquetFile(path)
    if HEIGHT_MAP_LIST_COLUMN not in source.schema_arrow.names:
        return  # a table dataset: ingest writes the keys only
    for batch in source.iter_batches(batch_size=batch_rows):
        column = batch.column(HEIGHT_MAP_LIST_COLUMN)
        maps = column.values.to_numpy(zero_copy_only=False).reshape(-1, HEIGHT_MAP_SIZE)
        yield (
            batch.column(RUN_ID).to_numpy(zero_copy_only=False),
            batch.column(STEP).to_numpy(zero_copy_only=False),
            maps,
        )


def _map_features(batches: Iterable, settings: Mapping) -> pd.DataFrame:
    parts = []
    for run_ids, steps, maps in batches:
        part = terrain_features(maps, settings)
        if settings["sinkage"]:
            part["rim_height"] = rim_clearance_height(maps, settings)
        part.insert(0, STEP, steps.astype(np.int32))
        part.insert(0, RUN_ID, run_ids)
        parts.append(part)
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def derive_inputs(
    table: pd.DataFrame,
    height_maps: Iterable | None,
    settings: Mapping,
    excluded: Sequence[str],
    log: Callable[[str], None] | None = None,
) -> tuple[pd.DataFrame, list[dict]]:
    """The ingest table with the derived input columns appended.

    Parameters
    ----------
    table : DataFrame
        the ingest table (``run_id, step`` and the input columns).
    height_maps : iterable of ``(run_id, step, maps)`` batches, or None
        from :func:`read_height_maps`; None or empty: no terrain inputs.
    settings : resolved derived settings (:func:`resolve_derived_settings`).
    excluded : the target and the leak columns. They are removed before any
        value is computed and put back unchanged at the end.
    log : optional callable taking one line of text.

    Returns
    -------
    table : DataFrame sorted by (run_id, step): the ingest columns, then the
        derived ones (float64).
    made : one record per derived column: ``column, kind, from``, plus one
        ``{column: None, kind, skipped}`` record per requested step the data
        do not allow.
    """
    table = table.sort_values([RUN_ID, STEP], kind="stable").reset_index(drop=True)
    if not settings["enabled"]:
        return table, []
    excluded = [c for c in excluded if c in table.columns]
    inputs = table.drop(columns=excluded)  # from here on nothing can see the target
    acc = _Derived(log or (lambda _line: None))
    if settings["slip"]:
        _slip_inputs(acc, inputs, settings)
    if settings["terrain"] or settings["sinkage"]:
        _height_map_inputs(acc, inputs, height_maps, settings)
    history = settings["history"]
    if history["lags"] or history["windows"]:
        _history_inputs(acc, inputs, excluded, history)

    clash = sorted(set(acc.derived) & set(table.columns))
    if clash:
        raise DerivedError(f"derive: derived column {clash[0]!r} already exists in the table")
    out = pd.concat([table, pd.DataFrame(acc.derived, index=table.index)], axis=1)
    for record in acc.made:
        record.setdefault("skipped", None)
    return out, acc.made


class _Derived:
    """The derived columns made so far, in order, and their records."""

    def __init__(self, say):
        self.say = say
        self.derived: dict[str, np.ndarray] = {}
        self.made: list[dict] = []

    def add(self, column: str, values: np.ndarray, kind: str, source: str) -> None:
        self.derived[column] = values
        self.made.append({"column": column, "kind": kind, "from": source})

    def skipped(self, kind: str, why: str) -> None:
        self.made.append({"column": None, "kind": kind, "from": None, "skipped": why})
        self.say(f"derive: no {kind} inputs ({why})")


def _slip_inputs(acc: _Derived, inputs: pd.DataFrame, settings: Mapping) -> None:
    """The slip ratio and its shear-memory variants (:func:`shear_memory_variants`)."""
    missing = [c for c in SLIP_INPUTS if c not in inputs.columns]
    if missing:
        acc.skipped("slip", f"no column {missing[0]}")
        return
    source = ", ".join(SLIP_INPUTS)
    slip = slip_ratio(
        inputs["angular_velocity_y"].to_numpy(),
        inputs["velocity_x"].to_numpy(),
        settings["wheel_radius"],
        settings["slip_speed_floor"],
    )
    acc.add("slip", slip, "slip", source)
    kinematics = (
        inputs["angular_velocity_y"].to_numpy(),
        inputs["velocity_x"].to_numpy(),
        run_starts(inputs),
        settings["wheel_radius"],
    )
    step, floor = settings["time_step"], settings["slip_speed_floor"]
    for name, variant in shear_memory_variants(settings).items():
        if variant["model"] == "relaxed":
            values = relaxed_slip(*kinematics, variant["length"], step, floor, variant["unloading"])
        else:
            scale = settings["slip_direction_scale"]
            values = mobilised_slip(*kinematics, variant["length"], step, floor, scale)
        acc.add(name, values, "slip", source)


def _height_map_inputs(acc: _Derived, inputs, height_maps, settings: Mapping) -> None:
    """The terrain inputs and the sinkage from the height maps, aligned by (run, step)."""
    features = _map_features(height_maps or (), settings)
    if features.empty:
        for kind in ("terrain", "sinkage"):
            if settings[kind]:
                acc.skipped(kind, "the dataset has no height maps")
        return
    keys = inputs[[RUN_ID, STEP]]
    aligned = keys.merge(features, on=[RUN_ID, STEP], how="left", validate="one_to_one")
    if aligned[list(TERRAIN_COLUMNS)].isna().any().any():
        row = int(np.flatnonzero(aligned[TERRAIN_COLUMNS[0]].isna())[0])
        raise DerivedError(
            f"derive: no height map for run {keys[RUN_ID].iat[row]!r} step {keys[STEP].iat[row]}"
        )
    for column in settings["terrain"] or ():
        acc.add(column, aligned[column].to_numpy(dtype=float), "terrain", "height map")
    if not settings["sinkage"]:
        return
    if "coordinate_z" not in inputs.columns:
        acc.skipped("sinkage", "no column coordinate_z")
        return
    rim_bottom = inputs["coordinate_z"].to_numpy() - settings["wheel_radius"]
    sinkage = aligned["rim_height"].to_numpy(dtype=float) - rim_bottom
    acc.add("sinkage", sinkage, "sinkage", "height map, coordinate_z")


def _history_inputs(acc: _Derived, inputs, excluded, history: Mapping) -> None:
    """Lags and trailing means, within each run, of the ``history.columns``."""
    starts = run_starts(inputs)
    for column in history["columns"]:
        if column in excluded:
            raise DerivedError(
                f"config: features.derived.history.columns names {column!r},"
                " the target or a leak column"
            )
        if column in acc.derived:
            values = acc.derived[column]
        elif column in inputs.columns and column not in (RUN_ID, STEP):
            values = inputs[column].to_numpy(dtype=float)
        else:
            acc.skipped("history", f"no column {column}")
            continue
        for lag in history["lags"]:
            acc.add(f"{column}_lag{lag}", lagged(values, starts, lag), "history", column)
        for window in history["windows"]:
            name = f"{column}_mean{window}"
            acc.add(name, trailing_mean(values, starts, window), "history", column)
