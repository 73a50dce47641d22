"""The live viewer: a local web page showing the skeleton, sensor status, features and rules.

`ViewerServer` serves the page and a Server-Sent Events stream on 127.0.0.1; `ViewerFeed` observes a
run and publishes its poses to it. See docs/viewer.md.
"""

from bodypad.viewer.errors import ViewerAddressError, ViewerError, ViewerPortInUseError
from bodypad.viewer.feed import ViewerFeed
from bodypad.viewer.server import DEFAULT_HOST, DEFAULT_PORT, ViewerServer

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "ViewerAddressError", "ViewerError", "ViewerFeed", "ViewerPortInUseError",
           "ViewerServer"]
