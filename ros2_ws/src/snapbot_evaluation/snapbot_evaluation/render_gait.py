#!/usr/bin/env python3
"""Render a Snapbot trajectory like the paper's Figs. 7-8: a strip of
snapshots and a short animation (GIF), from an oblique chase view and from
the ceiling camera (bird's eye).

    source scripts/env.sh
    scripts/run_node.sh snapbot_evaluation render_gait --gait trot --out runs/gait          # built-in gaits
    scripts/run_node.sh snapbot_evaluation render_gait --trajectory traj.npz --repeats 3   # arrays t (N,), q (N, 8)
    scripts/run_node.sh snapbot_evaluation render_gait --run runs/sim --context go_straight  # a trained policy (what deploy plays)
    scripts/run_node.sh snapbot_evaluation render_gait --run runs/sim --variant servos_weak  # on a robot that is not the model

Writes OUT/strip_chase.png, OUT/strip_ceiling.png, OUT/anim.gif and prints
the pose change. It plays what an episode plays: from the home pose the
lead-in to the trajectory's first point and the hold there (the reward
node's settings), then the trajectory; times and the pose change count from
the trajectory's start. Without the lead-in a first point far from home
was a jump at the servos' full speed, which can throw the robot on its
back (what the evaluator, which leads in, never sees). The goal goes
through the same Plan validation as the action, so a goal the robot would
refuse is refused here too. In the
ceiling view each foot is marked: filled green while it touches the floor,
red ring while it is in the air (the paper's Fig. 8).
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import cv2
import imageio.v2 as imageio
import mujoco
import numpy as np

from snapbot_description import load_joint_table, make_plan
from snapbot_episode.episode import lead_in, one_goal
from snapbot_episode.rewards import load_contexts
from snapbot_episode.settings import RewardSettings
from snapbot_description import gaits
from snapbot_sim.simulator import SnapbotSim
from snapbot_sim.variants import variant


def load_trajectory(args, table):
    if args.run:
        from dlpg_learner.run import load_policy, policy_cycle
        from dlpg_learner.settings import LearnerSettings
        trainer = load_policy(args.run)
        rate = LearnerSettings.from_values().rate
        return policy_cycle(trainer, load_contexts().index(args.context), table, rate)
    if args.trajectory:
        data = np.load(args.trajectory)
        return data['t'], data['q']
    if args.gait == 'trot':
        return gaits.trot(table=table)
    return gaits.turn(args.gait.replace('turn_', ''), table=table)


def mark_feet(img: np.ndarray, sim: SnapbotSim, feet, floor: int) -> np.ndarray:
    """Each foot on the ceiling image: filled green on the floor, a red ring in the air."""
    img = img.copy()
    touching = {c.geom1 if c.geom2 == floor else c.geom2 for c in sim.data.contact[:sim.data.ncon]
                if floor in (c.geom1, c.geom2)}
    cam = sim.camera_model()
    for g in feet:
        u, v = cam.project(sim.data.geom_xpos[g])
        if g in touching:
            cv2.circle(img, (int(round(u)), int(round(v))), 6, (0, 200, 0), -1, cv2.LINE_AA)
        else:
            cv2.circle(img, (int(round(u)), int(round(v))), 6, (220, 0, 0), 2, cv2.LINE_AA)
    return img


def label(img: np.ndarray, text: str) -> np.ndarray:
    img = img.copy()
    cv2.putText(img, text, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (0, 0, 0), 2, cv2.LINE_AA)
    return img


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--gait', choices=['trot', 'turn_left', 'turn_right'], default='trot')
    ap.add_argument('--trajectory', help='.npz with t (N,) s and q (N, 8) rad in joint-table order')
    ap.add_argument('--run', help="a run directory: play its policy's trajectory for --context")
    ap.add_argument('--context', default='go_straight', choices=load_contexts())
    ap.add_argument('--repeats', type=int, default=3)
    ap.add_argument('--snapshots', type=int, default=6, help='images in each strip')
    ap.add_argument('--fps', type=float, default=10.0, help='animation frames per sim second')
    ap.add_argument('--variant', help='play on a robot that is not the model (snapbot_sim config/variants.yaml)')
    ap.add_argument('--out', default='runs/render_gait')
    args = ap.parse_args()

    table = load_joint_table()
    try:
        robot = variant(args.variant) if args.variant else {}
        t, q = load_trajectory(args, table)
    except ValueError as e:   # RunRefused too: a missing or damaged run, in one line
        raise SystemExit(f'render_gait: {e}') from None
    plan = make_plan(table.names, t, q, args.repeats, table)
    s = RewardSettings.from_values()
    lead_t, lead_q = lead_in(table.home, plan.positions[0], table.velocity, s.lead_in_time)
    goal_t, goal_q, begin = one_goal(lead_t, lead_q, s.lead_in_hold, plan)
    goal = make_plan(table.names, goal_t, goal_q, 1, table)
    sim = SnapbotSim(image_width=480, image_height=360, camera_height=1.0, **robot)
    chase = mujoco.Renderer(sim.model, 360, 480)
    view = mujoco.MjvCamera()
    view.type = mujoco.mjtCamera.mjCAMERA_FREE
    view.distance, view.elevation, view.azimuth = 0.75, -30.0, 135.0
    torso = sim.model.body('torso').id
    feet = [sim.model.geom(f'{leg}_foot').id for leg in ('fl', 'fr', 'rl', 'rr')]
    floor = sim.model.geom('floor').id
    tilts = []

    snap_times = set(np.round(np.linspace(begin, goal.duration, args.snapshots) * args.fps).astype(int))
    frames, chase_strip, ceiling_strip = [], [], []

    def capture(s: SnapbotSim) -> None:
        if s.time >= begin - 1e-9:
            tilts.append(s.tilt())
        view.lookat[:] = s.data.xpos[torso]
        chase.update_scene(s.data, camera=view)
        a = chase.render()
        b = mark_feet(s.render_camera(), s, feet, floor)
        frames.append(np.hstack([a, b]))
        k = len(frames) - 1
        if k in snap_times:
            chase_strip.append(label(a, f't = {s.time - begin:.1f} s'))
            ceiling_strip.append(label(b, f't = {s.time - begin:.1f} s'))

    sim.add_observer(1.0 / args.fps, capture)
    result = sim.execute(goal)
    # Row i of the track is taken just before command i + 1: row len(lead_t) - 1
    # at the trajectory's first command.
    start, end = sim.last_run.pose[len(lead_t) - 1], sim.last_run.pose[-1]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(out / 'strip_chase.png', np.hstack(chase_strip))
    imageio.imwrite(out / 'strip_ceiling.png', np.hstack(ceiling_strip))
    imageio.mimsave(out / 'anim.gif', frames[::2], duration=2.0 / args.fps, loop=0)
    chase.close()
    sim.close()
    dx, dy = end[:2] - start[:2]
    print(f'{len(plan)} commands, {plan.duration:.2f} s on {args.variant or "the model"}, success={result.success}, '
          f'max tracking error {result.max_tracking_error:.3f} rad')
    print(f'moved dx {dx * 100:+.1f} cm, dy {dy * 100:+.1f} cm, turned {math.degrees(end[2] - start[2]):+.1f} deg, '
          f'largest tilt {math.degrees(max(tilts)):.0f} deg')
    print(f'wrote {out}/strip_chase.png, strip_ceiling.png, anim.gif ({len(frames[::2])} frames)')


if __name__ == '__main__':
    main()
