"""The embedded wheel–soil simulator (docs/simulator.md; docs/architecture.md section 3).

Two fidelities driven by the same per-run scenario (paired runs):

* ``"terra"``: low fidelity, TerRA-like one-point elasto-plastic contact
  (:mod:`wheelgp.simulate.terra`);
* ``"scm"``: medium fidelity, SCM-like soil-node grid with ruts and
  bulldozing (:mod:`wheelgp.simulate.scm`).

``write_dataset`` writes raw run files exactly in the ingest contract;
``simulate_runs`` returns the same runs in memory; ``sample_scenarios``
exposes the shared scenarios. Commands: ``python -m bench.stats``,
``python -m bench.simulate``, ``python -m bench.learnability``.
"""

from wheelgp.simulate.dataset import (
    FIDELITIES,
    FORMATS,
    SimulationResult,
    batch_count,
    run_file_name,
    run_table,
    simulate_batch,
    simulate_runs,
    write_dataset,
)
from wheelgp.simulate.scenario import SOIL_MODES, TESTBED, Scenarios, Testbed, sample_scenarios

__all__ = [
    "FIDELITIES",
    "FORMATS",
    "SOIL_MODES",
    "TESTBED",
    "Scenarios",
    "SimulationResult",
    "Testbed",
    "batch_count",
    "run_file_name",
    "run_table",
    "sample_scenarios",
    "simulate_batch",
    "simulate_runs",
    "write_dataset",
]
