"""Make ``sim_bridge`` importable from a source checkout (without a colcon build)."""

import os
import sys

try:
    import sim_bridge  # noqa: F401
except ImportError:
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
