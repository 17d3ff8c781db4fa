# Source this file (bash): the workspace environment, with DDS kept on this machine.
#   source scripts/env.sh
# Sets up ROS (system /opt/ros/jazzy or the venv's wheels), the venv, the built workspace, and the
# DDS isolation every ROS process here must run with.
_lfd_ws=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
_lfd_venv="$_lfd_ws/.venv"
if [ ! -f "$_lfd_venv/ros_mode" ]; then
  echo "env.sh: no environment yet; run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
if [ "$(cat "$_lfd_venv/ros_mode")" = system ]; then
  source /opt/ros/jazzy/setup.bash
fi
source "$_lfd_venv/bin/activate"
if [ "$(cat "$_lfd_venv/ros_mode")" = wheels ]; then
  # The wheels install a ROS prefix into the venv itself.
  export AMENT_PREFIX_PATH="$_lfd_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
  export CMAKE_PREFIX_PATH="$_lfd_venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
fi
if [ -f "$_lfd_ws/install/local_setup.bash" ]; then
  source "$_lfd_ws/install/local_setup.bash"
  # The nodes' console scripts live where `ros2 run` looks; the wheels have no `ros2`, so put them on PATH.
  for _lfd_pkg in "$_lfd_ws"/install/*/; do
    _lfd_bin="${_lfd_pkg}lib/$(basename "$_lfd_pkg")"
    [ -d "$_lfd_bin" ] || continue
    case ":$PATH:" in *":$_lfd_bin:"*) ;; *) PATH="$_lfd_bin:$PATH" ;; esac
  done
  export PATH
fi

# DDS must never leave this machine: loopback discovery only, no static peers, and a domain of our own
# (a random one in 61-101 unless the caller chose; the test suite claims a free one in 1-60 per run;
# on Linux, ids above 101 put DDS ports into the ephemeral port range).
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_STATIC_PEERS
# LOCALHOST limits discovery, not where Fast DDS binds: this profile puts its sockets on 127.0.0.1
# (transports only; RMW_FASTRTPS_USE_QOS_FROM_XML unset so the nodes keep the QoS they code).
export FASTRTPS_DEFAULT_PROFILES_FILE="$_lfd_ws/src/dmp_lfd/dmp_lfd/ros/fastdds_loopback.xml"
unset RMW_FASTRTPS_USE_QOS_FROM_XML
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$(( (RANDOM % 41) + 61 ))}"
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# Offscreen rendering on the CPU.
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-egl}"
unset _lfd_ws _lfd_venv _lfd_bin _lfd_pkg
