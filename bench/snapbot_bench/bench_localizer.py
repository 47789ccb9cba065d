#!/usr/bin/env python3
"""Localizer benchmark on MuJoCo renders of the sim's default camera (640x480).

Speed: frames per second of Localizer.process (detect + pose + checks) on
one core (OpenCV limited to one thread), with a baseline measured in the
same run on the same frames: the bare HSV conversion and the two colour
thresholds, which any colour-marker localizer must do. The ratio says how
much the Hough circles, moments and pose cost on top, independent of the
machine's speed.

Accuracy: position and heading error against the sim's ground truth on a
grid of poses across the view, as rendered, with image noise, and with the
image dimmed/brightened; and along two walking gaits.

  scripts/bench.sh bench_localizer [--frames 300] [--grid 8 6]
"""
import argparse
import math
import os
import time
from pathlib import Path

os.environ.setdefault('MUJOCO_GL', 'egl')
import cv2  # noqa: E402
import numpy as np  # noqa: E402

from snapbot_localizer.calibration import Calibration  # noqa: E402
from snapbot_localizer.detector import to_hsv  # noqa: E402
from snapbot_localizer.localizer import Localizer, LocalizerSettings  # noqa: E402
from snapbot_sim.simulator import SnapbotSim  # noqa: E402

PKG = Path(__file__).resolve().parents[1] / 'ros2_ws/src/snapbot_localizer'


def grid(sim, s, nx, ny, seed=0):
    cm = sim.camera_model()
    c = cm.floor_point(np.array([[0, 0], [cm.width - 1, cm.height - 1]]), s.marker_height)
    m = s.marker_distance / 2 + 0.035
    (x0, y0), (x1, y1) = np.sort(c[:, :2], axis=0) + [[m, m], [-m, -m]]
    rng = np.random.default_rng(seed)
    return [(x, y, rng.uniform(-math.pi, math.pi)) for x in np.linspace(x0, x1, nx) for y in np.linspace(y0, y1, ny)]


def timed(fn, frames, reps):
    n = 0
    t0 = time.perf_counter()
    for _ in range(reps):
        for f in frames:
            fn(f)
            n += 1
    return n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--frames', type=int, default=300, help='frames timed per method')
    ap.add_argument('--grid', type=int, nargs=2, default=(8, 6), help='accuracy poses: nx ny')
    args = ap.parse_args()
    cv2.setNumThreads(1)
    s = LocalizerSettings.from_params_file(PKG / 'config/localizer.yaml')
    loc = Localizer(Calibration.load(PKG / 'config/calibration_sim.yaml'), s)
    sim = SnapbotSim()
    poses = grid(sim, s, *args.grid)

    frames, truth = [], []
    for p in poses:
        sim.reset(*p)
        frames.append(sim.render_camera())
        truth.append(sim.body_pose())
    lo = {c: (np.array(getattr(s, f'{c}_hsv_low'), np.uint8), np.array(getattr(s, f'{c}_hsv_high'), np.uint8))
          for c in ('yellow', 'blue')}

    def baseline(img):
        hsv = to_hsv(img)
        return [cv2.inRange(hsv, *lo[c]) for c in lo]

    def full(img):
        loc.reset()
        return loc.process(img, 1.0)

    reps = max(1, args.frames // len(frames))
    timed(full, frames[:5], 1)   # warm-up
    base_fps = timed(baseline, frames, reps)
    loc_fps = timed(full, frames, reps)
    h, w = frames[0].shape[:2]
    print(f'speed, {w}x{h}, one OpenCV thread, {reps * len(frames)} frames each:')
    print(f'  baseline (HSV conversion + 2 thresholds): {base_fps:8.1f} fps')
    print(f'  localizer (detect + pose + checks):       {loc_fps:8.1f} fps  '
          f'= {loc_fps / base_fps:.3f} x baseline, {1000 / loc_fps:.2f} ms a frame')

    def noise(sigma):
        def f(img, k):
            return np.clip(img + np.random.default_rng(k).normal(0, sigma, img.shape), 0, 255).astype(np.uint8)
        return f
    conditions = {
        'as rendered': lambda img, k: img,
        'noise sigma 10': noise(10.0),
        'half brightness': lambda img, k: (img * 0.5).astype(np.uint8),
        'brighter (x1.15 + 40)': lambda img, k: np.clip(img * 1.15 + 40, 0, 255).astype(np.uint8),
        'half brightness + noise 6': lambda img, k: noise(6.0)((img * 0.5).astype(np.uint8), k),
    }
    print(f'\naccuracy vs ground truth, {len(poses)} poses over the view ({args.grid[0]}x{args.grid[1]} grid, '
          'random headings):')
    print(f'  {"condition":28s} {"found":>7s} {"pos mean":>9s} {"p95":>6s} {"max mm":>7s} '
          f'{"yaw mean":>9s} {"p95":>6s} {"max deg":>7s}')
    for name, tf in conditions.items():
        pe, ye = [], []
        for k, (img, (x, y, yaw)) in enumerate(zip(frames, truth)):
            est = full(tf(img, k))
            if est.ok:
                pe.append(1000 * math.hypot(est.x - x, est.y - y))
                ye.append(math.degrees(abs(math.remainder(est.yaw - yaw, 2 * math.pi))))
        pe, ye = np.array(pe), np.array(ye)
        print(f'  {name:28s} {len(pe):3d}/{len(frames):<3d} {pe.mean():9.2f} {np.percentile(pe, 95):6.2f} '
              f'{pe.max():7.2f} {ye.mean():9.3f} {np.percentile(ye, 95):6.3f} {ye.max():7.3f}')

    # While walking: frames every 0.05 s of sim time through 6 s gaits (3 cycles).
    from snapbot_description import load_joint_table, make_plan
    from snapbot_description import gaits
    table = load_joint_table()
    print('\nwhile walking (frames every 0.05 s, 3 cycles from (-0.3, -0.2, 0.3)); the torso tilts:')
    for name, (t, q) in (('trot', gaits.trot()), ('turn left', gaits.turn('left'))):
        walk = SnapbotSim()
        snaps = []
        walk.reset(-0.3, -0.2, 0.3)
        walk.add_observer(0.05, lambda w: snaps.append((w.time, w.snapshot()[1], w.body_pose())))
        walk.execute(make_plan(table.names, t, q, 3, table))
        loc.reset()
        pe, ye, rejected = [], [], 0
        for ts, qpos, (x, y, yaw) in snaps:
            est = loc.process(walk.render_camera(qpos), 10.0 + ts)
            if not est.ok:
                rejected += 1
                continue
            pe.append(1000 * math.hypot(est.x - x, est.y - y))
            ye.append(math.degrees(abs(math.remainder(est.yaw - yaw, 2 * math.pi))))
        walk.close()
        pe, ye = np.array(pe), np.array(ye)
        print(f'  {name:28s} {len(pe):3d}/{len(snaps):<3d} {pe.mean():9.2f} {np.percentile(pe, 95):6.2f} '
              f'{pe.max():7.2f} {ye.mean():9.3f} {np.percentile(ye, 95):6.3f} {ye.max():7.3f}'
              f'   ({rejected} rejected)')
    sim.close()


if __name__ == '__main__':
    main()
