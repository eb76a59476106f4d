"""wheelgp: Gaussian-process surrogates of wheel-soil simulations.

The library behind the Snakemake pipeline, organised by stage so that the
folder tree reads like the DAG: ``simulate`` -> ``ingest`` -> ``split`` ->
``features`` (statistics of all rows; selection on the training runs) ->
``pca`` -> ``kernels``/``search`` -> ``evaluate`` -> ``plots``/``tables``.
Nothing here imports Snakemake; the rule scripts are plumbing.

Importing the package tunes glibc's allocator to keep freed memory
(:mod:`wheelgp.allocator`; ``WHEELGP_KEEP_FREED_MEMORY=0`` switches it off).
"""

from wheelgp.allocator import keep_freed_memory

__version__ = "0.1.0"

keep_freed_memory()
