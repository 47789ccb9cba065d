#!/usr/bin/env python3
"""How many times faster than real time a 6 s Snapbot episode runs.

Baselines measured in the same run: the raw simulator (SnapbotSim.execute,
no ROS), without and with a 10 Hz camera rendered in the loop. Then the same
episode through /snapbot/execute_trajectory on a sim_node process over DDS
(private domain), camera off and at 10 Hz with this script subscribed to the
images. Each figure is the median of --episodes runs.

    scripts/bench.sh bench_sim [--episodes 5]
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from snapbot_bench import ROOT  # noqa: E402

sys.path.insert(0, str(ROOT / 'tests'))  # the process harness of the tests

from harness.domain import isolate_ros_environment  # noqa: E402
from snapbot_description import load_joint_table, make_plan  # noqa: E402
from snapbot_description import gaits  # noqa: E402
from snapbot_sim.simulator import SnapbotSim  # noqa: E402

EPISODE = 6.0  # s: a 2 s trajectory repeated 3 times, as in the paper


def raw(episodes: int, camera_rate: float) -> float:
    table = load_joint_table()
    t, q = gaits.trot()
    plan = make_plan(table.names, t, q, 3, table)
    sim = SnapbotSim()
    if camera_rate > 0:
        sim.render_camera()  # create the GL context outside the timing
        sim.add_observer(1.0 / camera_rate, lambda s: s.render_camera())
    walls = []
    for _ in range(episodes):
        sim.reset()
        start = time.perf_counter()
        sim.execute(plan)
        walls.append(time.perf_counter() - start)
    sim.close()
    return statistics.median(walls)


def through_action(episodes: int, camera_rate: float) -> tuple[float, int]:
    from sensor_msgs.msg import Image
    from snapbot_interfaces.action import ExecuteTrajectory
    from snapbot_interfaces.srv import ResetSim

    from harness.ros_client import ros_session
    from snapbot_ros.trajectory_server import trajectory_msg

    table = load_joint_table()
    t, q = gaits.trot()
    goal = ExecuteTrajectory.Goal(trajectory=trajectory_msg(table.names, t, q), repeats=3)
    with ros_session(Path(tempfile.mkdtemp(prefix='bench_sim_'))) as (procs, ros):
        procs.launch('snapbot_sim', 'sim_node', params={'camera_rate': camera_rate})
        client = ros.wait_for_action(ExecuteTrajectory, '/snapbot/execute_trajectory')
        reset = ros.wait_for_service(ResetSim, '/snapbot_sim/reset')
        frames = ros.collect(Image, '/camera/image_raw', 2)
        if camera_rate > 0:
            ros.spin_until(lambda: frames, 30.0, 'a camera frame')
        walls, counts = [], []
        for _ in range(episodes):
            ros.call(reset, ResetSim.Request())
            frames.clear()
            start = time.perf_counter()
            status, result = ros.execute(client, goal, timeout=120.0)
            walls.append(time.perf_counter() - start)
            counts.append(len(frames))
            assert result.success, result.message
        return statistics.median(walls), int(statistics.median(counts))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--episodes', type=int, default=5)
    args = ap.parse_args()
    isolate_ros_environment()
    n = args.episodes
    rows = []
    base = raw(n, 0.0)
    base_cam = raw(n, 10.0)
    rows.append(('raw SnapbotSim.execute, no camera', base, base, ''))
    rows.append(('raw SnapbotSim.execute, camera 10 Hz in the loop', base_cam, base_cam, ''))
    wall, _ = through_action(n, 0.0)
    rows.append(('action via sim_node, no camera', wall, base, ''))
    wall, got = through_action(n, 10.0)
    rows.append(('action via sim_node, camera 10 Hz', wall, base_cam, f'{got} frames received'))
    print(f'{EPISODE:.0f} s episode (trot, 121 commands at 20 Hz), median of {n}:')
    print(f'{"configuration":52s} {"wall s":>8s} {"x real time":>12s} {"vs raw":>8s}')
    for name, wall, ref, note in rows:
        print(f'{name:52s} {wall:8.3f} {EPISODE / wall:12.1f} {ref / wall:8.2f}  {note}')


if __name__ == '__main__':
    main()
