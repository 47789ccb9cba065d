#!/usr/bin/env bash
# The main job: train DLPG on the simulated Snapbot through the node graph
# (sim_node, localizer_node, reward_node, learner_node), the paper's
# curriculum by default. Installs what it needs on first use.
#   scripts/train_sim.sh [--camera] [--wall-clock] [--nominal] [--fast] [--resume] [--sim-param NAME:=VALUE]...
#                        [--workers N] [--variant NAME] [--fine-tune FROM] [--fewer-episodes] [--robot-reset] [RUN_DIR]
#                        [learner --ros-args ...]
#   scripts/train_sim.sh runs/quick --ros-args -p stage_episodes:=[20,20]
#   scripts/train_sim.sh --ros-args -p seed:=1          (a new runs/sim-...-seed1)
# Without RUN_DIR every run gets a new directory, runs/sim-YYYYmmdd-HHMMSS-seedN
# (printed). A directory that holds a run is refused unless --resume is given
# (then with the same learner parameters it was started with).
# The sim trains on a floor whose friction is drawn anew at every reset, from
# the learner's seed, and on a 25 % heavier robot (snapbot_sim
# config/training.yaml); --nominal trains on the nominal model alone.
# --variant NAME trains on a robot that is not the model (snapbot_sim
# config/variants.yaml: weaker servos, a heavier robot, another floor): the
# model with that variant's parameters, neither drawn nor made heavier.
# --fine-tune FROM starts a new run with the policy of FROM (a run directory,
# or a shipped policy directory or policy.pt) and fine-tunes it: 100 episodes
# of small noise on the final stage's reward (dlpg_learner config/fine_tune.yaml).
# The path for a new robot: train here, fine-tune there. E.g.
#   scripts/train_sim.sh --variant servos_weak --fine-tune ros2_ws/src/dlpg_learner/policies/snapbot_gaits
# --fewer-episodes learns from scratch in fewer episodes: one stage of the
# Scratch profile (600 episodes), an update every 15 on the best fifth, a fall
# narrowing its context's band, and the model shield (dlpg_learner
# config/fewer_episodes.yaml; docs/gaits.md, the model shield). Not with --fine-tune.
# --robot-reset trains with the robot's reset instead of the sim's: the robot
# walks itself back between episodes, the sim carries it back only as the
# person at the robot would (a fall, out of the workspace), and each carry-back
# is in the sim's log (snapbot_bringup config/robot_reset.yaml; docs/graph.md,
# walk-back).
# --fast trains on a cheaper sim, about 1.4 times as fast through the graph:
# a 4 ms physics step and the ground-truth pose at the camera's 10 Hz
# (snapbot_sim config/fast.yaml; other results than the default's, the
# evaluator still plays the gaits on the default physics; docs/speed.md).
# Episodes are scored on the sim's ground-truth pose; --camera puts the
# rendered camera and the localizer in the loop instead. The episode side
# runs on the sim's clock (use_sim_time), the sim many times faster than real
# time (start_graph.sh's factors); --wall-clock runs without sim time (then the
# camera path plays in real time, 6 s an episode). The learner keeps no time
# of the sim's (its episode_timeout is a wait for a reply, its status a
# heartbeat a wall second), so it does not take the sim's /clock.
# --sim-param sets one sim parameter (repeatable), e.g. real_time_factor:=100.0
# (start_graph.sh's --sim-param; snapbot_sim config/sim.yaml). --workers N
# trains on N sims at once (start_graph.sh --workers; faster where there are
# cores for them, not reproducible; their rewards on /wN/dlpg/reward).
# Watch it: `ros2 topic echo /dlpg/reward` (on a ROS install), or
# tail -f RUN_DIR/episodes.jsonl; every node's log, the learner's too, in
# RUN_DIR/logs (appended per start). Ctrl-C or SIGTERM stops the learner first
# (its checkpoint is written), then the graph; a node that ends stops it all.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
run_dir="" pose=--ground-truth graph_args=() resume=false
sim_params=(--sim-params "$ROOT/ros2_ws/src/snapbot_sim/config/training.yaml")
sim_set=() fast=() variant="" fine_tune="" every=() fewer=false
workers=1
while [[ ${1:-} =~ ^--(camera|wall-clock|resume|nominal|fast|sim-param|workers|variant|fine-tune|fewer-episodes|robot-reset)$ ]]; do
  if [[ $1 == --camera ]]; then pose=""
  elif [[ $1 == --fewer-episodes ]]; then fewer=true
  elif [[ $1 == --robot-reset ]]; then every=(--params "$ROOT/ros2_ws/src/snapbot_bringup/config/robot_reset.yaml")
  elif [[ $1 == --resume ]]; then resume=true
  elif [[ $1 == --nominal ]]; then sim_params=()
  elif [[ $1 == --fast ]]; then fast=(--sim-params "$ROOT/ros2_ws/src/snapbot_sim/config/fast.yaml")
  elif [[ $1 == --sim-param ]]; then
    [[ ${2:-} == *:=* ]] || { echo "--sim-param needs NAME:=VALUE, got '${2:-}'" >&2; exit 2; }
    sim_set+=(--sim-param "$2"); shift
  elif [[ $1 == --workers ]]; then
    [[ ${2:-} =~ ^[1-9][0-9]*$ ]] || { echo "--workers needs a count of at least 1, got '${2:-}'" >&2; exit 2; }
    workers=$2; shift
  elif [[ $1 == --variant ]]; then
    [[ -n ${2:-} && ${2:-} != -* ]] || { echo "--variant needs a NAME (snapbot_sim config/variants.yaml)" >&2; exit 2; }
    variant=$2; shift
  elif [[ $1 == --fine-tune ]]; then
    [[ -e ${2:-/nonexistent} ]] || { echo "--fine-tune needs a run directory or a policy.pt, got '${2:-}'" >&2; exit 2; }
    fine_tune=$(realpath "$2"); shift
  else graph_args+=(--wall-clock); fi
  shift
done
if [[ ${1:-} == -h || ${1:-} == --help ]]; then sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0; fi
if [[ ${1:-} == -* && $1 != --ros-args ]]; then
  echo "train_sim.sh: unknown option '$1' (options come first, then RUN_DIR, then --ros-args ...; --help)" >&2; exit 2
fi
if (($#)) && [[ $1 != --* ]]; then run_dir=$(realpath -m "$1"); shift; fi
if (($#)) && [[ $1 != --ros-args ]]; then
  echo "train_sim.sh: after RUN_DIR only the learner's --ros-args ..., got '$1' (--help)" >&2; exit 2
fi
if [[ $resume == true && -z $run_dir ]]; then echo "--resume needs the RUN_DIR to resume" >&2; exit 2; fi
if [[ $fewer == true && -n $fine_tune ]]; then
  echo "--fewer-episodes learns from scratch; --fine-tune starts from a policy: one or the other" >&2; exit 2
fi
bash "$ROOT/scripts/setup.sh"
if [[ -n $variant ]]; then   # that robot as it is: the model and the variant, nothing drawn
  robot=$(source "$ROOT/scripts/env.sh" && python -m snapbot_sim.variants "$variant") || exit 2
  sim_params=()
  while read -r v; do sim_set=(--sim-param "$v" "${sim_set[@]}"); done <<< "$robot"
fi
dlpg_config="" seed=-1
for a in "$@"; do
  [[ $a == dlpg_config:=* ]] && dlpg_config=${a#dlpg_config:=}
  [[ $a == seed:=* ]] && seed=${a#seed:=}
done
((seed < 0)) || sim_params+=(--sim-param seed:="$seed")  # else the sim's own seed (sim.yaml)
sim_params+=("${fast[@]}" "${sim_set[@]}")
if [[ -z $run_dir ]]; then  # named by time and the seed of the DLPG config the learner will read
  run_dir=$(source "$ROOT/scripts/env.sh" && python -c 'import sys
from dlpg_learner.run import fresh_run_dir
from dlpg.trainer import load_config
seed = int(sys.argv[3])
print(fresh_run_dir(seed if seed >= 0 else load_config(sys.argv[1] or None).seed, sys.argv[2]))' \
    "$dlpg_config" "$ROOT/runs" "$seed")
fi
echo "run directory: $run_dir"
# Before any node starts: a refused run starts nothing and touches no log.
check=(check "$run_dir"); [[ $resume == true ]] && check+=(--resume)
(source "$ROOT/scripts/env.sh" && python -m dlpg_learner.run "${check[@]}") || exit 2
mkdir -p "$run_dir/logs"
extra=("$@")
[[ ${extra[0]:-} == --ros-args ]] && extra=("${extra[@]:1}")
learner=(-p run_dir:="$run_dir" -p resume:=$resume)
[[ -z $fine_tune ]] || learner=(--params-file "$ROOT/ros2_ws/src/dlpg_learner/config/fine_tune.yaml"
                               -p start_from:="$fine_tune" "${learner[@]}")
[[ $fewer == false ]] || learner=(--params-file "$ROOT/ros2_ws/src/dlpg_learner/config/fewer_episodes.yaml"
                                 "${learner[@]}")
((workers == 1)) || learner+=(-p "workers:=[$(seq -s, -f 'w%g' 1 "$workers")]")
[[ -z $variant ]] || learner+=(-p evaluate_variant:="$variant")   # evaluate_every_update plays on it too
# One supervisor owns every node, the learner too (start_graph.sh): a signal to
# this script's pid reaches it, and a node that ends stops the training at once.
exec bash "$ROOT/scripts/start_graph.sh" sim $pose "${graph_args[@]}" "${sim_params[@]}" "${every[@]}" --workers "$workers" \
  --logs "$run_dir/logs" --learner "${learner[@]}" "${extra[@]}"
