#!/usr/bin/env bash
# The whole graph's speed: a short scripts/train_sim.sh run (learner, reward
# node, sim and, with --camera, the localizer, each its own process), timed
# from its 10th episode to its 70th, with the CPU time each node spent an
# episode, beside the sim alone playing a 6 s episode in the same run.
#   bench/train_sim.sh [--camera] [train_sim.sh options...]
# Prints x real time (6 s x episodes / wall s) and its ratio to the sim alone
# (SnapbotSim.execute of a 6 s trot) and to that trot's physics alone
# (MuJoCo's own mj_step timer inside it: what no graph can go below), each
# measured before and after the graph's run (the ratio to their mean).
# Uses ROS_DOMAIN_ID 94 unless ROS_DOMAIN_ID is set; the run goes to a temporary directory.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$ROOT/scripts/setup.sh" > /dev/null
source "$ROOT/scripts/env.sh"
export ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-94}
run=$(mktemp -d /tmp/bench_train_sim.XXXXXX)/run
first=10 last=70
# The sim alone and its mj_step alone (x real time), measured before and after
# the graph's run: this machine's speed drifts within minutes (docs/speed.md).
baselines() {
  python - <<'EOF'
import time

import mujoco
from snapbot_description import load_joint_table, make_plan
from snapbot_description.gaits import trot
from snapbot_sim.simulator import SnapbotSim
sim, table = SnapbotSim(seed=0), load_joint_table()
t, q = trot()
plan = make_plan(table.names, t, q, 3, table)
walls, physics = [], []
step = sim.data.timer[mujoco.mjtTimer.mjTIMER_STEP]
for _ in range(5):
    sim.reset()
    step.duration, t0 = 0.0, time.perf_counter()
    sim.execute(plan)
    walls.append(time.perf_counter() - t0)
    physics.append(step.duration)
# The median of each: execute() whole, and MuJoCo's own mj_step time within it.
print(float(plan.duration) / sorted(walls)[2], float(plan.duration) / sorted(physics)[2])
EOF
}
read -r base_a phys_a < <(baselines)
"$ROOT/scripts/train_sim.sh" "$@" "$run" --ros-args -p "stage_episodes:=[60,20]" > "$run.log" 2>&1 &
train=$!
trap 'kill -INT $(pgrep -P $train) $train 2> /dev/null || true' EXIT
episodes() { [[ -f $run/episodes.jsonl ]] && wc -l < "$run/episodes.jsonl" || echo 0; }
until (($(episodes) >= first)); do kill -0 $train 2> /dev/null || { cat "$run.log"; exit 1; }; sleep 0.2; done
cpu() {  # pid, CPU ticks, name: each node on this run's domain
  for p in $(pgrep -f 'lib/[a-z_]+/[a-z_]+_node'); do
    tr '\0' '\n' < /proc/$p/environ 2> /dev/null | grep -qx "ROS_DOMAIN_ID=$ROS_DOMAIN_ID" || continue
    name=$(tr '\0' ' ' < /proc/$p/cmdline | grep -o 'lib/[a-z_]*/[a-z_]*_node' | head -1) || continue
    echo "$p $(awk '{print $14 + $15}' /proc/$p/stat) ${name##*/}"
  done | sort
}
c0=$(cpu) n0=$(episodes) t0=$(date +%s.%N)
until (($(episodes) >= last)); do kill -0 $train 2> /dev/null || break; sleep 0.2; done
c1=$(cpu) n1=$(episodes) t1=$(date +%s.%N)
# The graph stopped first: a baseline timed beside the training's last
# episodes runs slower.
kill -INT $(pgrep -P $train) $train 2> /dev/null || true
wait $train 2> /dev/null || true
for _ in $(seq 50); do [[ -z $(cpu) ]] && break; sleep 0.2; done
read -r base_b phys_b < <(baselines)
python - "$n0" "$n1" "$t0" "$t1" "$base_a" "$base_b" "$phys_a" "$phys_b" "$(nproc)" "$(cut -d' ' -f1 /proc/loadavg)" <<EOF
import sys
n0, n1, t0, t1 = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
base_a, base_b, phys_a, phys_b = (float(a) for a in sys.argv[5:9])
base, physics = (base_a + base_b) / 2, (phys_a + phys_b) / 2
x = 6.0 * (n1 - n0) / (t1 - t0)
print(f'{n1 - n0} episodes in {t1 - t0:.1f} s: {x:.1f}x real time; the sim alone {base_a:.0f}x before, '
      f'{base_b:.0f}x after (graph / sim alone {x / base:.3f}), its mj_step alone {phys_a:.0f}x, {phys_b:.0f}x '
      f'(graph / mj_step {x / physics:.3f}); {sys.argv[9]} cores, load {sys.argv[10]}')
before = {l.split()[0]: (int(l.split()[1]), l.split()[2]) for l in """$c0""".splitlines() if l.strip()}
for line in """$c1""".splitlines():
    if line.strip() and line.split()[0] in before:
        pid, ticks, name = line.split()
        print(f'  {name}: {10 * (int(ticks) - before[pid][0]) / (n1 - n0):.0f} ms of CPU an episode')
EOF
