"""Fixtures used by tests in more than one folder; a folder's own fixtures are in its conftest.py."""

import os

import pytest

# Before any tests.support module is imported: its asserts report like the tests' own.
pytest.register_assert_rewrite("tests.support")


@pytest.fixture
def pty_pair():
    """{"master": fd, "slave": fd} of a fresh pseudo-terminal; a test may close either and set it to None."""
    master, slave = os.openpty()
    fds = {"master": master, "slave": slave}
    yield fds
    for fd in fds.values():
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass
