"""Write constraints.txt from the active environment: every installed distribution, pinned.

Distributions without an install record are skipped: the ROS wheels ship the egg-info of the ROS
packages inside them, which are not installable from an index.
"""

import importlib.metadata
import sys

HEADER = (
    "# Every transitive package, pinned. "
    "Regenerate: .venv/bin/python scripts/freeze_constraints.py\n"
)
SKIP = {"pip", "setuptools"}

pins = set()
for dist in importlib.metadata.distributions():
    name = dist.metadata["Name"]
    if dist.files is None or dist.read_text("RECORD") is None or name.lower() in SKIP:
        continue
    pins.add(f"{name}=={dist.version}")
sys.stdout.write(HEADER + "".join(f"{p}\n" for p in sorted(pins, key=str.lower)))
