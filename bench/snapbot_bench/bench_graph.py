#!/usr/bin/env python3
"""Where an episode's wall time goes on the ground-truth path, against the sim alone.

In one run, on the same --episodes proposals of a fresh DLPG run (seed 0):
- baseline: the sim alone plays each 6 s trajectory (SnapbotSim.execute);
- in-process: the whole episode, EpisodeRunner over SimIO (train_inproc.py's path);
- graph: sim_node and reward_node as `start_graph.sh sim --ground-truth` starts
  them (use_sim_time, --real-time-factor), RunEpisode called from this process;
  the reward node's stage times come from its debug log ("timing {...}");
- learner: the learner node's own work on each episode (TrainingRun: propose,
  then record = trainer incl. an update every 50, log lines, checkpoint).
Each figure is in ms, median and mean (means add up; an update comes every 50
episodes), and the mean as a multiple of the baseline's median measured in the
same run; then the CPU time of each node an episode, which the load does not
change as much as it does the wall time.

    nice -n 10 scripts/bench.sh bench_graph [--episodes 30]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

from snapbot_bench import ROOT  # noqa: E402

sys.path.insert(0, str(ROOT / 'tests'))  # the process harness of the tests

from dlpg.trainer import load_config  # noqa: E402
from dlpg_learner.run import TrainingRun, stages_from_params  # noqa: E402
from dlpg_learner.settings import LearnerSettings  # noqa: E402
from harness.domain import isolate_ros_environment  # noqa: E402
from snapbot_description import load_joint_table, make_plan  # noqa: E402
from snapbot_episode.episode import STAGES, EpisodeRunner  # noqa: E402
from snapbot_episode.rewards import load_contexts, load_reward_profiles  # noqa: E402
from snapbot_episode.settings import RewardSettings  # noqa: E402
from snapbot_evaluation.sim_io import SimIO  # noqa: E402
from snapbot_ros.settings import parse_overrides  # noqa: E402
from snapbot_sim.settings import SimConfig
from snapbot_sim.simulator import SnapbotSim  # noqa: E402

GROUND_TRUTH = '/snapbot_sim/ground_truth_pose'


def cpu_seconds(pid: int) -> float:
    """User + system CPU s of a process and its waited-for children (/proc/PID/stat)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return sum(int(f) for f in fields[11:15]) / os.sysconf('SC_CLK_TCK')


def graph_episodes(episodes, sim_params: dict, log_dir: Path):
    """Round-trip wall s, the reward node's stage timings, and the results, for each episode."""
    from snapbot_interfaces.srv import RunEpisode

    from harness.ros_client import ros_session
    from snapbot_ros.trajectory_server import trajectory_msg

    table = load_joint_table()
    log_dir.mkdir(parents=True, exist_ok=True)
    clock = {'use_sim_time': True}
    with ros_session(log_dir) as (procs, ros):
        procs.launch('snapbot_sim', 'sim_node', params={**sim_params, 'camera_rate': 0.0, **clock})
        reward = procs.launch('snapbot_episode', 'reward_node', args=['--ros-args', '--log-level', 'reward:=debug'],
                              params={'reset': 'sim', 'pose_topic': GROUND_TRUTH, **clock})
        client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
        walls, results = [], []
        cpu0 = {p.name: cpu_seconds(p.pid) for p in procs.procs}
        me0 = time.process_time()
        for ep, repeats in episodes:
            req = RunEpisode.Request(context=ep.context, reward_profile=ep.profile, repeats=repeats,
                                     trajectory=trajectory_msg(table.names, ep.times, ep.positions))
            start = time.perf_counter()
            res = ros.call(client, req, timeout=120)
            walls.append(time.perf_counter() - start)
            results.append(res)
        cpu = {name: cpu_seconds(p.pid) - cpu0[name] for name, p in zip(cpu0, procs.procs)}
        cpu['client (this process)'] = time.process_time() - me0
        ros.spin_for(0.5)  # the last debug line reaches the log
        timings = [json.loads(line.split('timing ', 1)[1]) for line in reward.output(tail=10**7).splitlines()
                   if 'timing {' in line]
        return walls, timings, results, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--episodes', type=int, default=30)
    ap.add_argument('--real-time-factor', type=float, default=50.0, help="the sim's (start_graph.sh's default)")
    ap.add_argument('--idle-time-factor', type=float, help="the sim's between goals (default: config/sim.yaml's)")
    ap.add_argument('--idle-fast-time', type=float, help='s of sim time after a goal or a reset at '
                    'the real-time factor (default: config/sim.yaml\'s)')
    ap.add_argument('--sim', action='append', default=[], metavar='NAME=VALUE',
                    help="another sim_node parameter (config/sim.yaml), e.g. --sim pose_rate=10")
    args = ap.parse_args()
    isolate_ros_environment()
    os.environ.setdefault('OMP_NUM_THREADS', '1')
    import torch
    torch.set_num_threads(1)

    learner = LearnerSettings.from_values().as_dict()
    settings = RewardSettings.from_values().episode_settings()
    table, profiles = load_joint_table(), load_reward_profiles()
    tmp = Path(tempfile.mkdtemp(prefix='bench_graph_'))
    run = TrainingRun(tmp / 'run', load_config(None, seed=0), stages_from_params(learner, profiles),
                      load_contexts(), table, learner['rate'], learner['repeats'])
    repeats = int(learner['repeats'])

    propose, eps = [], []
    for _ in range(args.episodes):
        t0 = time.perf_counter()
        eps.append(run.next_episode())
        propose.append(time.perf_counter() - t0)

    sim = SnapbotSim(seed=0)
    base = []
    for ep in eps:
        plan = make_plan(table.names, ep.times, ep.positions, repeats, table)
        sim.reset()
        t0 = time.perf_counter()
        sim.execute(plan)
        base.append(time.perf_counter() - t0)
    sim_s = repeats * float(eps[0].times[-1])

    runner = EpisodeRunner(SimIO(SnapbotSim(seed=0)), table, settings)
    inproc, inproc_stages, inproc_rewards = [], [], []
    for ep in eps:
        t0 = time.perf_counter()
        r = runner.run(profiles[ep.profile], ep.context, ep.times, ep.positions, repeats)
        inproc.append(time.perf_counter() - t0)
        inproc_stages.append(r.timing)
        inproc_rewards.append(r.score.reward.total)

    sim_params = {'real_time_factor': args.real_time_factor}
    if args.idle_time_factor is not None:
        sim_params['idle_time_factor'] = args.idle_time_factor
    if args.idle_fast_time is not None:
        sim_params['idle_fast_time'] = args.idle_fast_time
    try:
        sim_params.update(parse_overrides(args.sim, '--sim'))
    except ValueError as e:
        ap.error(str(e))
    sim_config = SimConfig.from_values(sim_params)
    walls, timings, results, cpu = graph_episodes([(ep, repeats) for ep in eps], sim_params, tmp / 'logs')
    records = []
    for ep, res in zip(eps, results):
        valid = res.success and res.result.valid
        run.record(ep, res.result.reward if valid else 0.0, valid)
        records.append(run.timing)

    b = statistics.median(base)
    med = statistics.median

    def row(name, values):
        v, m = med(values), statistics.fmean(values)
        print(f'| {name} | {1000 * v:.1f} | {1000 * m:.1f} | {m / b:.2f} |')

    print(f'{args.episodes} episodes of {sim_s:.0f} s sim time, load {os.getloadavg()[0]:.1f}; '
          f'graph: sim at real-time factor {sim_config.real_time_factor:g}, between goals '
          f'{sim_config.idle_time_factor:g} after {sim_config.idle_fast_time:g} s, use_sim_time')
    print('| what | ms, median | ms, mean | mean / baseline median |\n| --- | --- | --- | --- |')
    row('baseline: the sim alone plays the trajectory', base)
    row('in-process episode (EpisodeRunner on SimIO), whole', inproc)
    for s in STAGES:
        row(f'  in-process {s}', [t.get(s, 0.0) for t in inproc_stages])
    row('graph: RunEpisode round trip, whole', walls)
    row('  reward node service callback', [t['service'] for t in timings])
    for s in STAGES:
        row(f'  graph {s}', [t.get(s, 0.0) for t in timings])
    row('  round trip minus callback (DDS, client)', [w - t['service'] for w, t in zip(walls, timings)])
    row('learner: propose', propose)
    for k in ('learn', 'log', 'checkpoint'):
        row(f'learner: record, {k}', [r[k] for r in records])
    per_episode = statistics.fmean(walls) + statistics.fmean(propose) + statistics.fmean(
        [sum(r.values()) for r in records])
    valid = sum(r.success and r.result.valid for r in results)
    diffs = [abs(a - r.result.reward) for a, r in zip(inproc_rewards, results) if r.result.valid]
    print(f'graph + learner work: {1000 * per_episode:.0f} ms an episode, {sim_s / per_episode:.1f}x real time; '
          f'in-process {sim_s / (statistics.fmean(inproc) + statistics.fmean(propose)):.1f}x; '
          f'sim alone {sim_s / b:.0f}x')
    print(f'graph episodes valid: {valid}/{len(results)}; |graph reward - in-process reward|: '
          f'max {max(diffs, default=float("nan")):.3g}, median {med(diffs) if diffs else float("nan"):.3g}')
    print('CPU s an episode in the graph (load-independent): ' + ', '.join(
        f'{name} {1000 * v / len(eps):.0f} ms' for name, v in cpu.items()))
    for r in results:
        if not (r.success and r.result.valid):
            print(f'  not valid: {r.message}')


if __name__ == '__main__':
    main()
