#!/usr/bin/env bash
# The main job: train DLPG on the simulated Snapbot through the node graph
# (sim_node, localizer_node, reward_node, learner_node), the paper's
# curriculum by default. Installs what it needs on first use. Resumes a run
# that was stopped.
#   scripts/train_sim.sh [--camera] [--wall-clock] [RUN_DIR] [learner --ros-args ...]
#   scripts/train_sim.sh runs/quick --ros-args -p stage_episodes:=[20,20]
# Episodes are scored on the sim's ground-truth pose; --camera puts the
# rendered camera and the localizer in the loop instead. Every node runs on
# the sim's clock (use_sim_time), the sim many times faster than real time
# (start_graph.sh's factors); --wall-clock runs without sim time (then the
# camera path plays in real time, 6 s an episode).
# Watch it: `ros2 topic echo /dlpg/reward` (on a ROS install), or
# tail -f RUN_DIR/episodes.jsonl; logs in RUN_DIR/logs.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
run_dir="$ROOT/runs/sim" pose=--ground-truth clock=(-p use_sim_time:=true) graph_args=()
while [[ ${1:-} == --camera || ${1:-} == --wall-clock ]]; do
  if [[ $1 == --camera ]]; then pose=""; else clock=(); graph_args+=(--wall-clock); fi
  shift
done
if (($#)) && [[ $1 != --* ]]; then run_dir=$(realpath -m "$1"); shift; fi
bash "$ROOT/scripts/setup.sh"
mkdir -p "$run_dir/logs"
bash "$ROOT/scripts/start_graph.sh" sim $pose "${graph_args[@]}" --logs "$run_dir/logs" &
graph=$!
trap 'kill -TERM $graph 2>/dev/null; wait $graph 2>/dev/null || true' EXIT
extra=("$@")
[[ ${extra[0]:-} == --ros-args ]] && extra=("${extra[@]:1}")
"$ROOT/scripts/run_node.sh" dlpg_learner learner_node --ros-args -p run_dir:="$run_dir" "${clock[@]}" "${extra[@]}"
