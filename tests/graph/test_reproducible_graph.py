"""The same seed through the node graph (sim time, ground truth, one worker,
as scripts/train_sim.sh runs it) gives the same episode log.

The learner's side is the learner node's code path (TrainingRun) in this
process; each run gets a fresh sim and reward node, as two train_sim.sh runs
do, on the training sim (friction drawn at every reset, the heavier robot).
What made runs differ (docs/speed.md, reproducibility): between goals the
sim's world keeps running for as long as replies take on the wall clock, so
the state an episode started from, and where the poses fell along it, depended
on the wall clock, and a flailing trajectory turned that into centimetres. Now
the sim holds a robot at rest exactly (rest_hold) and its reset leaves it
held, the lead-in and the episode are one goal, and the reward node picks the
start and end pose, and the tilts (an Imu stamped like the poses), by their
sim-time stamps relative to the goal's start. So
the rewards are equal to the last bit, and so are the trajectories after the
updates, which learn from them."""
import math

import pytest
from graph.test_training_graph import PLAYED, TABLE
from snapbot_interfaces.srv import RunEpisode

from dlpg.trainer import load_config
from dlpg_learner.run import Stage, TrainingRun
from harness.processes import graph_config
from snapbot_episode.rewards import load_contexts
from snapbot_ros.trajectory_server import trajectory_msg

pytestmark = pytest.mark.integration
#: snapbot_sim config/training.yaml, what train_sim.sh trains on.
TRAINING_SIM = {'friction_scale': [0.8, 1.2], 'mass_scale': [1.25, 1.25]}
#: The episode log's fields that must be equal (EpisodeResult's names).
FIELDS = ('valid', 'outcome', 'reward', 'r_fwd', 'r_rot', 'r_mov', 'r_track', 'd_fwd', 'd_total',
          'heading_change', 'tracking_error', 'max_tilt', 'truncated', 'message')


def train(ros, procs, run_dir, factor, episodes=8):
    """Episodes as the learner node runs them, on a fresh sim and reward node:
    (the log's FIELDS, context, source and trajectory of each episode)."""
    config = graph_config('sim.yaml')   # the sim on ground truth in sim time, as train_sim.sh runs it
    sim = procs.launch('snapbot_sim', 'sim_node', name=f'sim_{run_dir.name}', args=config, params={
        **TRAINING_SIM, 'real_time_factor': factor})
    reward = procs.launch('snapbot_episode', 'reward_node', name=f'reward_{run_dir.name}', args=config)
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    config = load_config(hidden=(32, 32), latent_dim=4, rollouts_per_update=3, n_iters=5, batch_size=8, seed=5)
    run = TrainingRun(run_dir, config, [Stage('curriculum_1', 100)], load_contexts(), TABLE, *PLAYED)
    log = []
    for _ in range(episodes):
        ep = run.next_episode()
        res = ros.call(client, RunEpisode.Request(
            context=ep.context, reward_profile=ep.profile, repeats=3,
            trajectory=trajectory_msg(TABLE.names, ep.times, ep.positions)), timeout=120)
        valid = res.success and res.result.valid
        run.record(ep, res.result.reward if valid else 0.0, valid)
        log.append({**{f: getattr(res.result, f) for f in FIELDS}, 'success': res.success,
                    'context': ep.context, 'source': ep.proposal.source, 'positions': ep.positions.tolist()})
    run.close()
    for p in (reward, sim):
        p.stop()
        procs.procs.remove(p)
    ros.node.destroy_client(client)
    return log


def test_the_same_seed_gives_the_same_episode_log_through_the_graph(ros, procs, tmp_path):
    # Two real-time factors: a run's log must not depend on how fast the sim runs.
    a, b = train(ros, procs, tmp_path / 'a', 50.0), train(ros, procs, tmp_path / 'b', 20.0)
    assert sum(e['valid'] for e in a) >= 4, [e['message'] for e in a]  # something to learn from
    assert len({e['source'] for e in a}) == 2   # p0 and the policy, before and after the updates
    for i, (x, y) in enumerate(zip(a, b)):
        for key in x:
            same = x[key] == y[key] or (isinstance(x[key], float) and math.isnan(x[key]) and math.isnan(y[key]))
            assert same, (i, key, x[key], y[key])
