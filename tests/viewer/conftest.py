"""Fixtures for the viewer tests: a started server on a free port, closed afterwards."""

import pytest

from bodypad.viewer import ViewerServer


@pytest.fixture
def server():
    with ViewerServer(port=0) as srv:
        yield srv
