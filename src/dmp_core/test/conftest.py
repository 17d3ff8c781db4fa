"""Make the source tree importable when the package is not installed."""

import importlib.util
import os
import sys

if importlib.util.find_spec("dmp_core") is None:  # pragma: no cover
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
