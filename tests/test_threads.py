"""The workflow's one-thread-per-job environment."""

import os

from threadpoolctl import threadpool_info

from wheelgp.threads import THREAD_VARIABLES, one_thread_per_job


def test_unset_thread_variables_become_one_and_exported_values_win():
    environ = {"OMP_NUM_THREADS": "4", "MKL_NUM_THREADS": "", "PATH": "/bin"}
    added = one_thread_per_job(environ)
    assert environ["OMP_NUM_THREADS"] == "4"
    assert set(added) == set(THREAD_VARIABLES) - {"OMP_NUM_THREADS"}
    assert all(environ[name] == "1" for name in added)
    assert environ["PATH"] == "/bin"
    assert one_thread_per_job(environ) == {}


def test_the_test_processes_run_the_thread_count_conftest_sets():
    """tests/conftest.py sets the thread variables before numpy (imported there) loads its BLAS."""
    blas = [p for p in threadpool_info() if p["user_api"] == "blas"]
    assert blas and all(p["num_threads"] == int(os.environ["OPENBLAS_NUM_THREADS"]) for p in blas)
