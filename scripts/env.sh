# Source me (bash): a shell where the nodes, the interfaces and the tests work.
#   source scripts/env.sh
# Uses /opt/ros/jazzy when it exists, else the ROS 2 wheels in .venv.
# `--no-workspace` skips ros2_ws/install (used by setup.sh before the build).
# DDS: the domain is ROS_DOMAIN_ID if set, else SNAPBOT_DOMAIN_ID below (the
# one place the project's default lives; SNAPBOT_DOMAIN_DEFAULTED=1 says it
# was taken, which the start scripts say). Discovery and sockets stay on this
# host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, no static peers,
# scripts/fastdds.xml: loopback and shared memory) unless SNAPBOT_NETWORK=1
# (the scripts' --network): then the subnet, ROS_STATIC_PEERS if set,
# scripts/fastdds-network.xml, and ROS_DOMAIN_ID must be set (refused
# otherwise: domain 0 on a lab network is everyone's). See docs/graph.md, network.

_snapbot_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
_snapbot_venv="$_snapbot_root/.venv"
if [[ ! -x "$_snapbot_venv/bin/python" ]]; then
  echo "env.sh: no $_snapbot_venv yet; run scripts/setup.sh first" >&2
  return 1 2>/dev/null || exit 1
fi

# ROS setup files read unset variables: relax nounset while sourcing them.
_snapbot_u=$([[ $- == *u* ]] && echo 1)
set +u
if [[ -f /opt/ros/jazzy/setup.bash ]]; then
  source /opt/ros/jazzy/setup.bash
fi
export VIRTUAL_ENV="$_snapbot_venv"
case ":$PATH:" in *":$_snapbot_venv/bin:"*) ;; *) export PATH="$_snapbot_venv/bin:$PATH" ;; esac
if [[ "${1:-}" != "--no-workspace" && -f "$_snapbot_root/ros2_ws/install/setup.bash" ]]; then
  source "$_snapbot_root/ros2_ws/install/setup.bash"
fi
if [[ ! -f /opt/ros/jazzy/setup.bash ]]; then
  # The wheels' share/ (message packages, CMake configs) lives in the venv
  # prefix, which is not a colcon prefix: sourcing the workspace drops it.
  case ":${AMENT_PREFIX_PATH:-}:" in *":$_snapbot_venv:"*) ;; *)
    export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$_snapbot_venv" ;; esac
  case ":${CMAKE_PREFIX_PATH:-}:" in *":$_snapbot_venv:"*) ;; *)
    export CMAKE_PREFIX_PATH="${CMAKE_PREFIX_PATH:+$CMAKE_PREFIX_PATH:}$_snapbot_venv" ;; esac
fi
[[ -n "$_snapbot_u" ]] && set -u

export SNAPBOT_ROOT="$_snapbot_root"
# The benchmark package (bench/snapbot_bench) is plain Python outside ros2_ws.
case ":${PYTHONPATH:-}:" in *":$_snapbot_root/bench:"*) ;; *)
  export PYTHONPATH="$_snapbot_root/bench${PYTHONPATH:+:$PYTHONPATH}" ;; esac
SNAPBOT_DOMAIN_ID=0   # the project's default domain (a ROS install's default too, so `ros2` tools find it)
if [[ -z "${ROS_DOMAIN_ID:-}" ]]; then
  if [[ "${SNAPBOT_NETWORK:-0}" == 1 ]]; then
    echo "env.sh: --network needs ROS_DOMAIN_ID set, to a domain no one else on the network uses" \
         "(1-101; e.g. ROS_DOMAIN_ID=37 on both machines)" >&2
    return 2 2>/dev/null || exit 2
  fi
  export ROS_DOMAIN_ID=$SNAPBOT_DOMAIN_ID SNAPBOT_DOMAIN_DEFAULTED=1
fi
# Our own profiles are swapped with the range (a shell that sourced this before);
# anyone else's file is kept.
_snapbot_dds="$_snapbot_root/scripts/fastdds.xml"
case "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" in
  "" | "$_snapbot_dds" | "$_snapbot_root/scripts/fastdds-network.xml") _snapbot_ours=1 ;;
  *) _snapbot_ours= ;;
esac
if [[ "${SNAPBOT_NETWORK:-0}" == 1 ]]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET
  _snapbot_dds="$_snapbot_root/scripts/fastdds-network.xml"
else
  # Anything on the lab network could otherwise send the driver a trajectory.
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
  unset ROS_STATIC_PEERS
fi
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# Sockets on loopback (unless --network); reliable writers repair what a
# stalled reader missed within 0.1 s, not 3 s; a 60 s lease (fastdds.xml).
[[ -n "$_snapbot_ours" ]] && export FASTRTPS_DEFAULT_PROFILES_FILE="$_snapbot_dds"
# Offscreen MuJoCo rendering; osmesa is the slower fallback.
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PYOPENGL_PLATFORM="${PYOPENGL_PLATFORM:-$MUJOCO_GL}"
unset _snapbot_root _snapbot_venv _snapbot_u _snapbot_dds _snapbot_ours
