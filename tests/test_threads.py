"""The workflow's one-thread-per-job environment."""

from wheelgp.threads import THREAD_VARIABLES, one_thread_per_job


def test_unset_thread_variables_become_one_and_exported_values_win():
    environ = {"OMP_NUM_THREADS": "4", "MKL_NUM_THREADS": "", "PATH": "/bin"}
    added = one_thread_per_job(environ)
    assert environ["OMP_NUM_THREADS"] == "4"
    assert set(added) == set(THREAD_VARIABLES) - {"OMP_NUM_THREADS"}
    assert all(environ[name] == "1" for name in added)
    assert environ["PATH"] == "/bin"
    assert one_thread_per_job(environ) == {}
