import os
import sys

# Tests run from the source tree without an install: the package and its sibling dmp_core.
_HERE = os.path.dirname(os.path.abspath(__file__))
for _path in (
    os.path.dirname(_HERE),
    os.path.join(os.path.dirname(os.path.dirname(_HERE)), "dmp_core"),
):
    if _path not in sys.path:
        sys.path.insert(0, _path)
