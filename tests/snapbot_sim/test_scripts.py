"""scripts/run_node.sh snapbot_evaluation render_gait runs end to end, writes its strip and animation,
and plays a trajectory as an episode does."""
import re
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def test_render_gait_writes_strips_and_animation(tmp_path):
    out = subprocess.run(
        [sys.executable, '-m', 'snapbot_evaluation.render_gait', '--gait', 'turn_right',
         '--repeats', '1', '--snapshots', '3', '--out', str(tmp_path)],
        capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 'success=True' in out.stdout
    strip = imageio.imread(tmp_path / 'strip_ceiling.png')
    assert strip.shape == (360, 3 * 480, 3)
    assert imageio.imread(tmp_path / 'strip_chase.png').shape == (360, 3 * 480, 3)
    assert len(imageio.mimread(tmp_path / 'anim.gif')) > 5


def test_render_gait_leads_in_to_a_first_point_far_from_home(tmp_path):
    """As an episode does: a first point with every knee 0.6 rad from home is
    reached by the lead-in. Played straight from home, the first command was
    a jump at the servos' full speed: 0.47 rad behind, and the robot spun
    22 deg on the spot in a trajectory that holds still."""
    t = np.arange(40) * 0.05
    q = np.tile(np.where(np.arange(8) % 2 == 1, 0.6, 0.0), (40, 1))  # joint-table order: hip, knee, ...
    np.savez(tmp_path / 'far.npz', t=t, q=q)
    out = subprocess.run(
        [sys.executable, '-m', 'snapbot_evaluation.render_gait', '--trajectory', str(tmp_path / 'far.npz'),
         '--repeats', '1', '--snapshots', '2', '--out', str(tmp_path / 'out')],
        capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    error = float(re.search(r'max tracking error ([0-9.]+) rad', out.stdout).group(1))
    turned = float(re.search(r'turned ([-+0-9.]+) deg', out.stdout).group(1))
    assert error < 0.2 and abs(turned) < 5, out.stdout


def test_render_gait_plays_on_a_variant_and_names_the_known_ones_for_a_typo(tmp_path):
    """The weak-servo robot (30 % less torque) follows the same trot worse than the model."""
    def trot(*extra):
        return subprocess.run(
            [sys.executable, '-m', 'snapbot_evaluation.render_gait', '--gait', 'trot', '--repeats', '1',
             '--snapshots', '1', '--out', str(tmp_path), *extra], capture_output=True, text=True, timeout=120)

    def error(out):
        assert out.returncode == 0, out.stderr
        return float(re.search(r'max tracking error ([0-9.]+) rad', out.stdout).group(1))

    weak = trot('--variant', 'servos_weak')
    assert 'on servos_weak' in weak.stdout
    assert error(weak) > 1.5 * error(trot())
    typo = trot('--variant', 'servos_wek')
    assert typo.returncode != 0 and 'known: ' in typo.stderr and 'servos_weak' in typo.stderr
