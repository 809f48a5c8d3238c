"""quicknav-mav: rewrites MAVLink missions so that every leg flies around known obstacles.

The public API is re-exported here; see the README for a tour.
"""

from . import errors
from .errors import QuicknavError

__version__ = "0.1.0"

__all__ = ["QuicknavError", "__version__", "errors"]
