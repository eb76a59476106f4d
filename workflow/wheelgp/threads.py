"""One numerical thread per pipeline job: ``-j N`` runs N jobs on N cores.

OpenBLAS (numpy's linear algebra) and OpenMP (scikit-learn's gradient-boosted
trees) start one thread per core in every process unless told otherwise.
Snakemake tells them only for ``shell:`` rules; a ``script:`` job inherits the
workflow's environment. Under ``snakemake -j2`` on two cores that is two jobs
of two threads each, and threads that spin while waiting for a core are
costly. On the 2-core machines this project is measured on, two processes side
by side took 4.6 s per 200-iteration tree fit of 700 rows with two OpenMP
threads each and 0.31 s with one, and 225 ms against 80 ms per Matern-5/2
likelihood-and-gradient step of a 600-row GP with two BLAS threads each and
with one (``docs/architecture.md``, section 5).

The pipeline's own parallelism is processes: the simulator's workers and a
search's ``n_jobs`` candidate workers (which limit their BLAS to one thread
each, :mod:`wheelgp.search.candidates`). So the workflow sets every variable
below to 1 where the environment does not set it already
(:func:`one_thread_per_job`, called from ``workflow/rules/common.smk``); a
value the user exported wins.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

#: The thread-count variables of OpenMP and of the BLAS builds numpy and scipy ship with.
THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)


def one_thread_per_job(environ: MutableMapping[str, str] | None = None) -> dict[str, str]:
    """Set each of :data:`THREAD_VARIABLES` that ``environ`` (default ``os.environ``)
    lacks to ``"1"``; return the ones it set."""
    environ = os.environ if environ is None else environ
    added = {name: "1" for name in THREAD_VARIABLES if not environ.get(name)}
    environ.update(added)
    return added
