#!/usr/bin/env bash
# Start the episode side of the node graph and keep it running until Ctrl-C:
#   scripts/start_graph.sh sim     sim_node + localizer_node + reward_node (default)
#   scripts/start_graph.sh robot   driver_node + localizer_node + reward_node
#   scripts/start_graph.sh robot-sim   the robot's configuration against the sim:
#                   driver_node on the sim's servos (a Dynamixel bus on a pty),
#                   localizer_node on the sim's camera, reward_node waiting for
#                   the robot in its workspace; the sim carries a fallen or
#                   escaped robot back like the operator. Real time, wall clock.
# Options:
#   --ground-truth  sim only: score episodes on the sim's ground-truth pose, no
#                   camera and no localizer. Without it the sim renders the
#                   camera for the localizer.
#   --real-time-factor F  sim only: how much faster than real time the sim may
#                   run (default with --ground-truth 100, or 50 with --workers
#                   2 or more: the fastest on 2 cores, docs/speed.md; 0 = as fast as it
#                   can, the default with the camera, whose frames then wait
#                   for the localizer; docs/sim.md). Every node runs on the
#                   sim's /clock (use_sim_time), so the localizer's speed checks
#                   and the reward node's waits hold at any factor.
#   --wall-clock    sim only: no sim time, as before sim time existed: every
#                   stamp on the wall clock, the sim as fast as it can with
#                   --ground-truth and in real time with the camera (the
#                   localizer judges speed by the images' stamps).
#   --sim-params FILE    sim and robot-sim: a ros__parameters YAML over the sim's
#                   defaults (e.g. snapbot_sim config/training.yaml); repeatable
#   --sim-param NAME:=VALUE  sim and robot-sim: one sim parameter; repeatable
#   --workers N     sim only: N sims, each with its own reward node (and
#                   localizer), in namespaces /w1 ... /wN, each on its own sim's
#                   clock (/wN/clock), the sims seeded seed, seed+1, ...; a
#                   learner with workers:=[w1,...,wN] keeps them all busy. Not
#                   reproducible (episodes come back in any order). Default 1:
#                   one sim, no namespace.
#   --logs DIR      node logs (default runs/logs)
#   --camera-device DEV   robot: the ceiling camera the localizer opens (default 0)
#   --calibration FILE    robot: the localizer's floor calibration, written by
#                   `scripts/run_node.sh snapbot_localizer calibrate` (required)
#   --network       DDS discovery on the subnet instead of this host only, for a
#                   learner on another machine (same ROS_DOMAIN_ID there; see
#                   docs/graph.md, network). Anyone on that network can then
#                   move the robot: use SROS2 on a ROS install that has it.
# Then: scripts/run_node.sh dlpg_learner learner_node, or send episodes yourself.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
target=sim ground_truth=0 logs="$ROOT/runs/logs" camera_device=0 calibration="" wall_clock=0 factor="" workers=1
sim_extra=()
while (($#)); do
  case $1 in
    sim|robot|robot-sim) target=$1 ;;
    --ground-truth) ground_truth=1 ;;
    --real-time-factor) factor=$2; shift ;;
    --wall-clock) wall_clock=1 ;;
    --sim-params) sim_extra+=(--params-file "$(realpath "$2")"); shift ;;
    --sim-param) sim_extra+=(-p "$2"); shift ;;
    --workers) workers=${2:-}; shift ;;
    --logs) logs=$2; shift ;;
    --camera-device) camera_device=$2; shift ;;
    --calibration) calibration=$(realpath "$2"); shift ;;
    --network) export SNAPBOT_NETWORK=1 ;;
    *) echo "usage: $0 [sim|robot|robot-sim] [--ground-truth] [--real-time-factor F] [--wall-clock] [--sim-params FILE] [--sim-param NAME:=VALUE] [--workers N] [--logs DIR]" \
            "[--camera-device DEV] [--calibration FILE] [--network]" >&2
       exit 2 ;;
  esac
  shift
done
if ! [[ $workers =~ ^[1-9][0-9]*$ ]]; then echo "--workers needs a count of at least 1, got '$workers'" >&2; exit 2; fi
if ((workers > 1)) && [[ $target != sim ]]; then echo "--workers: $target has one robot" >&2; exit 2; fi
if [[ $target == robot && ${#sim_extra[@]} -gt 0 ]]; then
  echo "robot: --sim-params and --sim-param need a sim" >&2; exit 2
fi
if [[ $target == robot && -z $calibration ]]; then
  echo "robot: --calibration FILE is required (the sim's calibration would put every pose off)" >&2
  exit 2
fi
mkdir -p "$logs"
source "$ROOT/scripts/env.sh"
pids=()
stop() {
  trap - INT TERM EXIT
  # TERM, not INT: a non-interactive shell starts background jobs with SIGINT
  # ignored. rclpy shuts down cleanly on either.
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  done
}
trap stop INT TERM EXIT
start() {  # name package executable [args...]
  local name=$1; shift
  "$ROOT/scripts/run_node.sh" "$@" >"$logs/$name.log" 2>&1 &
  pids+=($!)
  echo "started $name (pid $!, log $logs/$name.log)"
}
reward_args=()
# Time: every node of a sim graph on the sim's /clock, unless --wall-clock.
clock=()
if [[ $target == sim && $wall_clock == 0 ]]; then
  clock=(-p use_sim_time:=true)
  # One worker: 100 (the sim no longer bounds the rate at 50); several share the cores: 50.
  [[ -n $factor ]] || factor=$( ((ground_truth)) && { ((workers > 1)) && echo 50.0 || echo 100.0; } || echo 0.0)
elif [[ $target == sim ]]; then
  [[ -n $factor ]] || factor=$( ((ground_truth)) && echo 0.0 || echo 1.0)
fi
if [[ $target == sim ]]; then
  seed=0  # the sims' seeds: the last seed:= given (else sim.yaml's), then one up a worker
  for a in "${sim_extra[@]}"; do [[ $a == seed:=* ]] && seed=${a#seed:=}; done
  for ((i = 1; i <= workers; i++)); do
    # Relative names throughout: a worker is the same graph in a namespace of its own.
    ns=() w="" seed_w=()
    ((workers == 1)) || { w=_w$i; ns=(-r __ns:=/w$i -r /clock:=/w$i/clock); seed_w=(-p seed:=$((seed + i - 1))); }
    sim_args=(--ros-args "${ns[@]}" -p real_time_factor:="$factor" "${clock[@]}")
    ((ground_truth)) && sim_args+=(-p camera_rate:=0.0)
    # In sim time the camera waits for the localizer (snapbot_sim.frame_gate).
    ((ground_truth || wall_clock)) || sim_args+=(-p camera_ack_topic:=snapbot_localizer/frame)
    start sim$w snapbot_sim sim_node "${sim_args[@]}" "${sim_extra[@]}" "${seed_w[@]}"
    if ((ground_truth)); then
      pose=(-p pose_topic:=snapbot_sim/ground_truth_pose)
    else
      pose=()
      start localizer$w snapbot_localizer localizer_node --ros-args "${ns[@]}" "${clock[@]}"
    fi
    start reward$w snapbot_episode reward_node --ros-args "${ns[@]}" -p reset:=sim "${clock[@]}" "${pose[@]}"
  done
elif [[ $target == robot-sim ]]; then
  ((ground_truth || wall_clock)) || [[ -n $factor ]] && {
    echo "robot-sim runs the robot's configuration: real time, wall clock, the camera" >&2; exit 2; }
  bus="$logs/servo_bus"  # the pty's link: the driver's port
  start sim snapbot_sim sim_node --ros-args -p servo_bus:="$bus" -p operator:=true -p real_time_factor:=1.0 \
    "${sim_extra[@]}"
  start driver snapbot_driver driver_node --ros-args -p port:="$bus"
  reward_args=(--ros-args -p reset:=workspace -p "tilt_topic:=''")
else
  [[ $ground_truth == 1 ]] && { echo "--ground-truth needs the sim" >&2; exit 2; }
  start driver snapbot_driver driver_node
  # No tilt source on the robot: falls are judged from the markers (docs/graph.md).
  reward_args=(--ros-args -p reset:=workspace -p "tilt_topic:=''")
fi
if [[ $target == robot ]]; then
  start localizer snapbot_localizer localizer_node --ros-args \
    -p camera_device:="$camera_device" -p calibration_file:="$calibration"
elif [[ $target == robot-sim ]]; then
  start localizer snapbot_localizer localizer_node --ros-args
fi
[[ $target == sim ]] || start reward snapbot_episode reward_node "${reward_args[@]}"
((workers == 1)) || echo "$workers workers: /w1 ... /w$workers (learner: -p \"workers:=[$(seq -s, -f 'w%g' 1 "$workers")]\")"
echo "graph up ($target, ROS_DOMAIN_ID=$ROS_DOMAIN_ID, discovery $ROS_AUTOMATIC_DISCOVERY_RANGE); Ctrl-C stops it"
wait -n "${pids[@]}" || true
echo "a node exited; stopping the graph (logs in $logs)" >&2
