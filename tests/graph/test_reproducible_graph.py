"""The same seed through the node graph (sim time, ground truth, one worker,
as scripts/train_sim.sh runs it): what is reproducible and what is not.

The learner's side is the learner node's code path (TrainingRun) in this
process, so that two runs share one sim and reward node.

Holds: the trajectories sampled before the first update (they depend on the
seed only) and the context and source of every episode.
Does not hold bit for bit: the rewards. Between goals the sim's world keeps
running at its real-time factor, so how long the robot stood (and settled)
before each goal, and where the pose samples fall along it, depends on the
wall clock. A smooth gait (the trot) then scores within millimetres
(tests/snapbot_sim/test_sim_time_graph.py), but an exploring trajectory that
flails amplifies the difference to centimetres of d_fwd, and the trajectories
after an update, which learn from those rewards, differ (docs/speed.md)."""
import pytest
from graph.test_training_graph import GROUND_TRUTH, TABLE
from snapbot_interfaces.srv import RunEpisode

from dlpg_learner.rewards import load_contexts
from dlpg_learner.run import Stage, TrainingRun
from dlpg_learner.trainer import load_config
from snapbot_ros.trajectory_server import trajectory_msg

pytestmark = pytest.mark.integration
SIM_TIME = {'use_sim_time': True}


def train(ros, client, run_dir, episodes=4):
    """Episodes as the learner node runs them; (log lines, the trajectories of d_prev)."""
    config = load_config(hidden=(32, 32), latent_dim=4, rollouts_per_update=3, n_iters=5, batch_size=8, seed=5)
    run = TrainingRun(run_dir, config, [Stage('curriculum_1', 100)], load_contexts(), TABLE)
    log = []
    for _ in range(episodes):
        ep = run.next_episode()
        res = ros.call(client, RunEpisode.Request(
            context=ep.context, reward_profile=ep.profile, repeats=3,
            trajectory=trajectory_msg(TABLE.names, ep.times, ep.positions)), timeout=120)
        valid = res.success and res.result.valid
        run.record(ep, res.result.reward if valid else 0.0, valid)
        log.append({'context': ep.context, 'source': ep.proposal.source, 'positions': ep.positions,
                    'valid': valid, 'message': res.message, 'd_fwd': res.result.d_fwd,
                    'heading': res.result.heading_change})
    run.close()
    return log


def test_the_same_seed_samples_the_same_trajectories_through_the_graph(ros, procs, tmp_path):
    procs.launch('snapbot_sim', 'sim_node', params={**SIM_TIME, 'real_time_factor': 50.0, 'camera_rate': 0.0})
    procs.launch('dlpg_learner', 'reward_node', params={**SIM_TIME, 'reset': 'sim', 'pose_topic': GROUND_TRUTH})
    client = ros.wait_for_service(RunEpisode, '/dlpg/run_episode', timeout=60)
    a, b = train(ros, client, tmp_path / 'a'), train(ros, client, tmp_path / 'b')
    assert [(e['context'], e['source']) for e in a] == [(e['context'], e['source']) for e in b]
    for i in range(3):   # before the first update: the seed alone decides
        assert (a[i]['positions'] == b[i]['positions']).all(), i
    # Not asserted: the rewards. A p0 trajectory flails; a start state that
    # differs by the idle physics between goals changes d_fwd by centimetres.
