"""The live viewer: a local web page showing the skeleton, sensor status, features and rules.

`ViewerServer` serves the page and a Server-Sent Events stream on 127.0.0.1; `ViewerStage` is the
pipeline stage that publishes poses to it. See docs/viewer.md.
"""

from bodypad.viewer.errors import ViewerAddressError, ViewerError, ViewerPortInUseError
from bodypad.viewer.server import DEFAULT_HOST, DEFAULT_PORT, ViewerServer
from bodypad.viewer.stage import ViewerFeaturesTap, ViewerStage, add_viewer, find_pose

__all__ = ["DEFAULT_HOST", "DEFAULT_PORT", "ViewerAddressError", "ViewerError", "ViewerPortInUseError",
           "ViewerFeaturesTap", "ViewerServer", "ViewerStage", "add_viewer", "find_pose"]
