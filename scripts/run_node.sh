#!/usr/bin/env bash
# Start one node of the workspace, like `ros2 run PKG EXE [ARGS]` on a ROS
# install (where ros2cli is missing, as with the PyPI wheels).
#   scripts/run_node.sh snapbot_sim sim_node --ros-args -p pose_rate:=20.0
# On its own defaults a node is a piece of the robot's wall-clock graph.
# --graph NAME starts it as a piece of one of snapbot_bringup's graphs instead
# (config/NAME.yaml, e.g. sim: on /clock, as scripts/start_graph.sh runs it):
#   scripts/run_node.sh --graph sim snapbot_sim sim_node
# DDS stays on this host; --network opens it to the subnet, for a node on
# another machine, with ROS_DOMAIN_ID set (docs/graph.md, network).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
graph=()
while (($#)); do
  case $1 in
    --network) export SNAPBOT_NETWORK=1; shift ;;
    --graph)
      file="$ROOT/ros2_ws/src/snapbot_bringup/config/${2:-}.yaml"
      if [[ -z ${2:-} || ! -f $file ]]; then
        echo "run_node: no graph '${2:-}'; one of:" $(ls "$ROOT/ros2_ws/src/snapbot_bringup/config" | sed 's/\.yaml$//') >&2
        exit 2
      fi
      graph=(--ros-args --params-file "$file"); shift 2 ;;
    *) break ;;
  esac
done
if (($# < 2)); then echo "usage: $0 [--network] [--graph NAME] PACKAGE EXECUTABLE [ARGS...]" >&2; exit 2; fi
source "$ROOT/scripts/env.sh"
pkg=$1 exe=$2; shift 2
bin="$ROOT/ros2_ws/install/$pkg/lib/$pkg/$exe"
if [[ ! -x "$bin" ]]; then
  echo "run_node: no executable $exe in package $pkg (built? scripts/setup.sh)" >&2
  ls "$ROOT/ros2_ws/install/$pkg/lib/$pkg" 2>/dev/null | sed 's/^/  available: /' >&2 || true
  exit 2
fi
exec "$bin" "${graph[@]}" "$@"
