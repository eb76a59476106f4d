"""The allocator setting that keeps freed n x n temporaries in the process."""

import sys

import pytest

from wheelgp import allocator


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc mallopt only")
def test_import_applies_the_setting_on_linux():
    import wheelgp  # noqa: F401

    assert allocator.applied() is True
    assert allocator.keep_freed_memory() is True


def test_the_environment_switches_it_off(monkeypatch):
    monkeypatch.setenv("WHEELGP_KEEP_FREED_MEMORY", "0")
    assert allocator.keep_freed_memory() is False
