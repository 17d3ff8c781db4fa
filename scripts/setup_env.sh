#!/usr/bin/env bash
# Creates the workspace's Python environment in .venv, from nothing:
#   - with /opt/ros/jazzy present: a venv on the system Python that sees ROS and installs only the
#     non-ROS packages;
#   - otherwise: ROS 2 Jazzy from the ros-jazzy-* PyPI wheels, with the fix their CMake files need.
# Idempotent: does nothing when the stamp matches the requirement files. Set LFD_ROS=wheels to force
# the wheels even where /opt/ros/jazzy exists.
set -euo pipefail
ws=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$ws/.venv"
stamp="$venv/.lfd_setup_stamp"

if [ -f /opt/ros/jazzy/setup.bash ] && [ "${LFD_ROS:-}" != wheels ]; then
  ros_mode=system
else
  ros_mode=wheels
fi
want=$(cat "$ws"/requirements*.txt "$ws/constraints.txt" "$0" | sha256sum | cut -c1-16)-$ros_mode
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi

if [ -f "$venv/ros_mode" ] && [ "$(cat "$venv/ros_mode")" != "$ros_mode" ]; then
  # A venv of the other ROS source would shadow this one's packages: start afresh.
  echo "[setup] $venv was made for ROS from $(cat "$venv/ros_mode"): removing it"
  rm -rf "$venv"
fi
echo "[setup] creating $venv (ROS from: $ros_mode)"
start=$(date +%s)
if [ "$ros_mode" = system ]; then
  # The system ROS was built against the system Python and numpy: the venv must use both.
  set +u; source /opt/ros/jazzy/setup.bash; set -u
  /usr/bin/python3 -m venv --system-site-packages "$venv"
  sys_numpy=$("$venv/bin/python" -c 'import numpy; print(numpy.__version__)')
  grep -v '^numpy==' "$ws/requirements.txt" > "$venv/requirements-system-ros.txt"
  "$venv/bin/pip" install -q "numpy==$sys_numpy" -r "$venv/requirements-system-ros.txt"
else
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip==26.3 setuptools==65.5.0
  "$venv/bin/pip" install -q -r "$ws/requirements.txt" -r "$ws/requirements-ros.txt" -c "$ws/constraints.txt"
  # The wheels' CMake exports name the build machine's Python and numpy include directories.
  py_inc=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  np_inc=$("$venv/bin/python" -c 'import numpy; print(numpy.get_include())')
  # (after a first run nothing matches any more: grep's exit 1 must not stop the script)
  { grep -rlE '/opt/python/cp311-cp311' "$venv/share" --include='*.cmake' 2>/dev/null || true; } | while read -r f; do
    sed -i -e "s|/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include|$np_inc|g" \
           -e "s|/opt/python/cp311-cp311/include/python3.11|$py_inc|g" "$f"
  done
fi
# Robot models for the simulator: only robosuite's asset files are used, so none of its dependencies.
"$venv/bin/pip" install -q --no-deps -r "$ws/requirements-assets.txt"
echo "$ros_mode" > "$venv/ros_mode"
echo "$want" > "$stamp"
echo "[setup] environment ready in $(( $(date +%s) - start )) s"
