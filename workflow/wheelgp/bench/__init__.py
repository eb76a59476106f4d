"""Benchmark and report commands, kept out of the science modules.

Each module is a command-line tool (``argparse``, printed tables); none is
imported by the pipeline:

* ``python -m wheelgp.bench.search``: fast likelihood vs sklearn, parallel
  candidate fits, wall time and structure recovery of every search method;
* ``python -m wheelgp.bench.evaluate``: cost of the evaluation stage on
  default-study-like data;
* ``python -m wheelgp.bench.simulate``: simulator throughput and peak memory;
* ``python -m wheelgp.bench.stats``: simulated column statistics beside the
  thesis's Tables 3.1/3.2;
* ``python -m wheelgp.bench.learnability``: is simulated ``force_x``
  learnable from the thesis's features, but not trivially;
* ``python -m wheelgp.bench.sparse``: our sparse GP (SGPR) against GPyTorch's
  on the same rows, kernel and inducing points (needs ``workflow/envs/bench.txt``);
* ``python -m wheelgp.bench.sparse_study``: sparse GPs on every training row
  against the exact subsample models and HGB on default-study data;
* ``python -m wheelgp.bench.multifidelity``: the multi-fidelity stage's AR1
  beside emukit's linear multi-fidelity model on the same split.
"""
