"""Test double: a RunEpisode server that scores a trajectory without a robot.

It answers like the reward node will (typed EpisodeResult, failure with a
reason for an unknown context or profile) so the service contract can be
tested across processes before the real reward node exists.
"""

from rclpy.node import Node
from snapbot_interfaces.msg import EpisodeResult
from snapbot_interfaces.srv import RunEpisode

from snapbot_episode.rewards import load_contexts, load_reward_profiles
from snapbot_ros.node_main import run_node

CONTEXTS = load_contexts()
PROFILES = sorted(load_reward_profiles())


class RunEpisodeDouble(Node):
    def __init__(self):
        super().__init__('run_episode_double')
        self.episodes = 0
        self.create_service(RunEpisode, '/dlpg/run_episode', self.run_episode)

    def run_episode(self, request, response):
        if request.context not in CONTEXTS:
            response.success = False
            response.message = f'unknown context {request.context!r}; expected one of {CONTEXTS}'
            return response
        if request.reward_profile not in PROFILES:
            response.success = False
            response.message = f'unknown reward profile {request.reward_profile!r}'
            return response
        self.episodes += 1
        points = request.trajectory.points
        # A deterministic stand-in score: the mean of the first joint's path.
        d_fwd = sum(p.positions[0] for p in points) / max(1, len(points)) if points else 0.0
        response.success = True
        response.result = EpisodeResult(
            episode_id=self.episodes, context=request.context,
            reward_profile=request.reward_profile, d_fwd=d_fwd,
            r_fwd=1000.0 * d_fwd, reward=1000.0 * d_fwd, valid=True,
            duration=float(request.repeats) * (points[-1].time_from_start.sec if points else 0))
        return response


def main():
    run_node(RunEpisodeDouble)


if __name__ == '__main__':
    main()
