#!/usr/bin/env bash
# Play the three gaits of a trained policy on the simulated Snapbot through
# the node graph, no training first: sim_node, reward_node, learner_node in
# deploy mode, then turn_left, turn_right, go_straight on /snapbot/command,
# each from where the robot stands, each printed as it ends (the walk last:
# it leaves the camera's view, and a gait is only measured in view).
#   scripts/play_gaits.sh [RUN_DIR]     (default: the policy that ships,
#                                        ros2_ws/src/dlpg_learner/policies/snapbot_gaits)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
policy=$(realpath "${1:-$ROOT/ros2_ws/src/dlpg_learner/policies/snapbot_gaits}")
bash "$ROOT/scripts/setup.sh"
logs=$(mktemp -d)
bash "$ROOT/scripts/start_graph.sh" sim --ground-truth --logs "$logs" &
graph=$!
"$ROOT/scripts/run_node.sh" dlpg_learner learner_node --ros-args -p mode:=deploy -p run_dir:="$policy" \
  -p use_sim_time:=true >"$logs/learner.log" 2>&1 &
learner=$!
ok=false
# The logs go with the graph when every gait played; after a failure they stay, and are named.
trap 'kill -TERM $learner $graph 2>/dev/null; wait $learner $graph 2>/dev/null || true
      if $ok; then rm -rf "$logs"; else echo "logs in $logs" >&2; fi' EXIT
for context in turn_left turn_right go_straight; do
  "$ROOT/scripts/send_command.sh" "$context" --wait 60 --result 120
done
ok=true
