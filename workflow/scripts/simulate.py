"""Snakemake script: one simulated dataset of raw run files (the ingest contract).

Expects:
    output.runs      the list of its run files (one folder), or the folder itself
    output.cost      JSON: seconds per run measured in this job (wheelgp.multifidelity.cost)
    params.fidelity, params.n_runs, params.seed, params.soil_mode, params.fmt, params.n_steps
    threads          worker processes
    log[0]
"""

from pathlib import Path

from wheelgp.io import write_json
from wheelgp.logs import log_to
from wheelgp.multifidelity.cost import SimulationClock
from wheelgp.simulate import run_file_name, write_dataset

log = log_to(snakemake.log[0], "simulate")

runs = snakemake.output.runs
p = snakemake.params
if isinstance(runs, str):
    out_dir = Path(runs)
    declared = [out_dir / run_file_name(i, p.fmt) for i in range(int(p.n_runs))]
else:
    declared = [Path(f) for f in runs]
    folders = {f.parent for f in declared}
    if len(folders) != 1:
        raise ValueError(f"simulate: declared run files span several folders: {sorted(folders)}")
    (out_dir,) = folders

clock = SimulationClock()
written = write_dataset(
    out_dir,
    fidelity=p.fidelity,
    n_runs=int(p.n_runs),
    seed=int(p.seed),
    soil_mode=p.soil_mode,
    fmt=p.fmt,
    n_steps=int(p.n_steps),
    workers=snakemake.threads,
    log=log,
)
if sorted(written) != sorted(declared):
    missing = sorted(set(declared) - set(written))
    extra = sorted(set(written) - set(declared))
    raise RuntimeError(
        f"simulate: written files differ from the declared outputs: "
        f"missing {missing[:5]}, unexpected {extra[:5]}"
    )
write_json(clock.cost(p.fidelity, int(p.n_runs), snakemake.threads), snakemake.output.cost)
