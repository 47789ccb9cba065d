#!/usr/bin/env bash
# Start the episode side of the node graph and keep it running until Ctrl-C,
# under one supervisor (snapbot_ros/supervisor.py): it owns every node, appends
# each one's log to DIR/NAME.log, and as soon as any node ends it stops them
# all (the learner first) and names the node with the end of its log. No node
# outlives it, even when it is killed outright.
# Each configuration is one parameter file of snapbot_bringup config/, given
# to every node (each takes its own section); this script picks it and passes
# on what the user gave:
#   scripts/start_graph.sh sim        sim_camera.yaml: sim_node + localizer_node + reward_node
#   scripts/start_graph.sh sim --ground-truth   sim.yaml: sim_node + reward_node scored on the
#                   sim's ground-truth pose, no camera (what train_sim.sh trains on)
#   scripts/start_graph.sh robot      robot.yaml: driver_node + localizer_node + reward_node
#   scripts/start_graph.sh robot-sim  robot_sim.yaml: the robot's configuration against the
#                   sim: driver_node on the sim's servos (a Dynamixel bus on a pty),
#                   localizer_node on the sim's camera, reward_node waiting for the
#                   robot in its workspace; the sim carries a fallen or escaped robot
#                   back like the operator. Real time, wall clock.
# Options:
#   --ground-truth  sim: score episodes on the sim's ground-truth pose, no camera
#                   and no localizer (sim.yaml).
#   --wall-clock    sim: no sim time: every stamp on the wall clock, the sim as
#                   fast as it can with --ground-truth and in real time with the
#                   camera (sim_wall_clock.yaml, sim_camera_wall_clock.yaml). Else
#                   every node runs on the sim's /clock (use_sim_time).
#   --workers N     sim: N sims (at most 8), each with its own reward node (and
#                   localizer), in namespaces /w1 ... /wN, each on its own sim's
#                   clock (/wN/clock) and seed (workers.yaml; with --ground-truth
#                   sim_workers.yaml); a learner with workers:=[w1,...,wN] keeps
#                   them all busy. Not reproducible (episodes come back in any
#                   order). Default 1: one sim, no namespace.
#   --sim-params FILE    sim and robot-sim: a ros__parameters YAML over the graph's
#                   (e.g. snapbot_sim config/training.yaml); repeatable
#   --sim-param NAME:=VALUE  sim and robot-sim: one sim parameter; repeatable
#   --params FILE   a ros__parameters YAML over the graph's for every node, the
#                   learner's too (e.g. snapbot_bringup config/robot_reset.yaml)
#   --real-time-factor F  the same as --sim-param real_time_factor:=F
#   --logs DIR      node logs (default runs/logs), appended; the nodes run there
#   --learner ARGS...   last: also learner_node with these ROS arguments
#                   (train_sim.sh's); its end is the graph's, its output also on
#                   the terminal, and a signal stops it first (its checkpoint).
#   --camera-device DEV   robot: the ceiling camera the localizer opens (robot.yaml: 0)
#   --calibration FILE    robot: the localizer's floor calibration, written by
#                   `scripts/run_node.sh snapbot_localizer calibrate` (required)
#   --network       DDS on the subnet instead of this host only, for a learner
#                   on another machine; needs ROS_DOMAIN_ID set (the same there;
#                   see docs/graph.md, network). Anyone on that network can then
#                   move the robot: use SROS2 on a ROS install that has it.
# Then: scripts/run_node.sh dlpg_learner learner_node, or send episodes yourself.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
GRAPHS="$ROOT/ros2_ws/src/snapbot_bringup/config"
target=sim ground_truth=0 logs="$ROOT/runs/logs" wall_clock=0 workers=1
sim_user=() localizer_user=() learner=() every=()
while (($#)); do
  case $1 in
    --learner) shift; learner=(--ros-args "$@"); break ;;
    sim|robot|robot-sim) target=$1 ;;
    --ground-truth) ground_truth=1 ;;
    --real-time-factor) sim_user+=(-p "real_time_factor:=$2"); shift ;;
    --wall-clock) wall_clock=1 ;;
    --sim-params) sim_user+=(--params-file "$(realpath "$2")"); shift ;;
    --sim-param) sim_user+=(-p "$2"); shift ;;
    --params) [[ -f ${2:-} ]] || { echo "--params needs a parameter file, got '${2:-}'" >&2; exit 2; }
              every+=(--params-file "$(realpath "$2")"); shift ;;
    --workers) workers=${2:-}; shift ;;
    --logs) logs=$2; shift ;;
    --camera-device) localizer_user+=(-p "camera_device:=$2"); shift ;;
    --calibration) localizer_user+=(-p "calibration_file:=$(realpath "$2")"); shift ;;
    --network) export SNAPBOT_NETWORK=1 ;;
    *) echo "usage: $0 [sim|robot|robot-sim] [--ground-truth] [--wall-clock] [--workers N] [--sim-params FILE]" \
            "[--sim-param NAME:=VALUE] [--params FILE] [--real-time-factor F] [--logs DIR] [--camera-device DEV] [--calibration FILE] [--network]" >&2
       exit 2 ;;
  esac
  shift
done
if ! [[ $workers =~ ^[1-9][0-9]*$ ]] || ((workers > 8)); then
  echo "--workers needs a count from 1 to 8 (workers.yaml's namespaces), got '$workers'" >&2; exit 2
fi
if ((workers > 1)) && [[ $target != sim ]]; then echo "--workers: $target has one robot" >&2; exit 2; fi
if [[ $target != sim ]] && ((ground_truth || wall_clock)); then
  echo "--ground-truth and --wall-clock need the sim; $target runs on the wall clock with the camera" >&2; exit 2
fi
if [[ $target == robot && ${#sim_user[@]} -gt 0 ]]; then
  echo "robot: --sim-params, --sim-param and --real-time-factor need a sim" >&2; exit 2
fi
if [[ $target == robot ]] && ! printf '%s\n' "${localizer_user[@]}" | grep -q '^calibration_file:='; then
  echo "robot: --calibration FILE is required (the sim's calibration would put every pose off)" >&2
  exit 2
fi
if [[ $target != robot && ${#localizer_user[@]} -gt 0 ]]; then
  echo "--camera-device and --calibration are the robot's" >&2; exit 2
fi
case $target in
  robot) graph=robot.yaml ;;
  robot-sim) graph=robot_sim.yaml ;;
  *) if ((ground_truth && wall_clock)); then graph=sim_wall_clock.yaml
     elif ((ground_truth && workers > 1)); then graph=sim_workers.yaml
     elif ((ground_truth)); then graph=sim.yaml
     elif ((wall_clock)); then graph=sim_camera_wall_clock.yaml
     else graph=sim_camera.yaml; fi ;;
esac
graph_args=(--params-file "$GRAPHS/$graph")
((workers == 1)) || graph_args+=(--params-file "$GRAPHS/workers.yaml")
graph_args+=("${every[@]}")
mkdir -p "$logs"
logs=$(realpath "$logs")
source "$ROOT/scripts/env.sh"
cd "$logs"  # the nodes' working directory: robot_sim.yaml's pty link is made here
procs=()
start() {  # name package executable [ns args...] -- every node gets the graph's file, then its own
  local name=$1 pkg=$2 exe=$3; shift 3
  procs+=(--proc "$name" "$ROOT/scripts/run_node.sh" "$pkg" "$exe" --ros-args "$@")
}
echo "graph: $graph$( ((workers == 1)) || echo ' + workers.yaml')"
if [[ $target == sim ]]; then
  for ((i = 1; i <= workers; i++)); do
    # Relative names throughout: a worker is the same graph in a namespace of its own.
    ns=() w=""
    ((workers == 1)) || { w=_w$i; ns=(-r __ns:=/w$i -r /clock:=/w$i/clock); }
    start sim$w snapbot_sim sim_node "${ns[@]}" "${graph_args[@]}" "${sim_user[@]}"
    ((ground_truth)) || start localizer$w snapbot_localizer localizer_node "${ns[@]}" "${graph_args[@]}"
    start reward$w snapbot_episode reward_node "${ns[@]}" "${graph_args[@]}"
  done
else
  if [[ $target == robot-sim ]]; then
    start sim snapbot_sim sim_node "${graph_args[@]}" "${sim_user[@]}"
  fi
  start driver snapbot_driver driver_node "${graph_args[@]}"
  start localizer snapbot_localizer localizer_node "${graph_args[@]}" "${localizer_user[@]}"
  start reward snapbot_episode reward_node "${graph_args[@]}"
fi
((workers == 1)) || echo "$workers workers: /w1 ... /w$workers (learner: -p \"workers:=[$(seq -s, -f 'w%g' 1 "$workers")]\")"
main=()
if ((${#learner[@]})); then
  start learner dlpg_learner learner_node "${graph_args[@]}" "${learner[@]:1}"
  main=(--main learner --console learner)
fi
domain="ROS_DOMAIN_ID=$ROS_DOMAIN_ID"
[[ -n "${SNAPBOT_DOMAIN_DEFAULTED:-}" ]] && domain+=" (unset: the default, shared with any graph on this computer on $ROS_DOMAIN_ID)"
echo "$domain, discovery $ROS_AUTOMATIC_DISCOVERY_RANGE, logs in $logs; Ctrl-C stops it"
exec python -m snapbot_ros.supervisor --logs "$logs" "${main[@]}" "${procs[@]}"
