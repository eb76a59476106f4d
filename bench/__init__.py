"""Benchmark and measurement commands, outside the library.

Each module is a command-line tool (``argparse``, printed tables) run from the
repository root as ``python -m bench.<name>``; it imports the library
(``wheelgp``), and neither the library nor the pipeline imports it. Optional
packages of these commands only are pinned in ``bench/requirements.txt``.

* ``python -m bench.search``: fast likelihood vs sklearn, parallel
  candidate fits, wall time and structure recovery of every search method;
* ``python -m bench.evaluate``: cost of the evaluation stage on
  default-study-like data;
* ``python -m bench.simulate``: simulator throughput and peak memory;
* ``python -m bench.stats``: simulated column statistics beside the
  thesis's Tables 3.1/3.2;
* ``python -m bench.learnability``: is simulated ``force_x``
  learnable from the thesis's features, but not trivially;
* ``python -m bench.sparse``: our sparse GP (SGPR) against GPyTorch's
  on the same rows, kernel and inducing points (needs ``bench/requirements.txt``);
* ``python -m bench.sparse_study``: sparse GPs on every training row
  against the exact subsample models and HGB on default-study data;
* ``python -m bench.run_term``: the SE-ARD GP with white noise and with
  the run term on growing numbers of rows for the hyperparameters;
* ``python -m bench.multifidelity``: the multi-fidelity stage's AR1
  beside emukit's linear multi-fidelity model on the same split;
* ``python -m bench.autoemulate`` and ``python -m bench.svgp``: AutoEmulate's
  default flow and GPyTorch's SVGP on a finished result folder, against its
  final models and peers with the pipeline's by-run intervals
  (``bench.compare``).
"""
