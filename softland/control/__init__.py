"""Classical (non-learned) controllers."""

from softland.control.baseline import BaselineController

__all__ = ["BaselineController"]
