"""The walk-back with the run's own gaits, through the graph in separate
processes on the sim with the robot's reset (snapbot_bringup robot_reset.yaml,
in sim time): a run fine-tuned from the shipped policy, whose episodes from the
policy pass the gait criteria, walks the robot back with its own gaits once
they have passed; before that with the hand-written ones."""
from pathlib import Path

import pytest

from dlpg_learner.run import read_episodes
from harness.processes import graph_config

pytestmark = pytest.mark.integration
POLICY = Path(__file__).resolve().parents[2] / 'ros2_ws/src/dlpg_learner/policies/snapbot_gaits'
FINE_TUNE = Path(__file__).resolve().parents[2] / 'ros2_ws/src/dlpg_learner/config/fine_tune.yaml'


def test_a_run_walks_the_robot_back_with_its_own_gaits_once_they_pass(ros, procs, tmp_path):
    config = graph_config('sim.yaml', 'robot_reset.yaml')
    procs.launch('snapbot_sim', 'sim_node', args=config, params={'real_time_factor': 30.0})
    procs.launch('snapbot_episode', 'reward_node', args=config)
    run = tmp_path / 'run'
    learner = procs.launch('dlpg_learner', 'learner_node', args=[*config, '--params-file', str(FINE_TUNE)],
                           params={'run_dir': str(run), 'start_from': str(POLICY), 'stage_episodes': [60],
                                   'walk_back_own_after': 3, 'context_from_place': True})

    def walks():   # read as it is written: a line cut mid-write is skipped, not an error
        return [e for e in read_episodes(run, 'events.jsonl') if e['event'] == 'walk_back']
    ros.spin_until(lambda: any(w['own'] for w in walks()), 600.0, "a walk-back with the run's own gaits")
    episodes = read_episodes(run)
    first = next(w for w in walks() if w['own'])
    # Own only once 3 of its episodes from the policy had passed: not from the start.
    assert walks()[0]['own'] == [] or walks()[0]['episodes_done'] >= 3
    assert first['episodes_done'] >= 3 and set(first['own']) <= {'turn_left', 'go_straight', 'turn_right'}
    assert first['ready'], first
    assert len(episodes) >= first['episodes_done']
    # Each episode's start-to-end distance, which keeps a turn that walks off the walk-back.
    assert all(0.0 <= e['d_moved'] < 2.0 for e in episodes if e['valid'])
    assert "the run's own" in learner.output(100_000)
    # Contexts chosen from where the robot stood (context_from_place) kept their
    # share of the batch: 20 = 7 + 7 + 6 (random draws would rarely split so).
    def valid():
        return [e['context'] for e in read_episodes(run) if e['valid']]
    ros.spin_until(lambda: len(valid()) >= 20, 600.0, 'a whole batch')
    batch = valid()[:20]
    assert sorted(batch.count(c) for c in set(batch)) == [6, 7, 7], batch
