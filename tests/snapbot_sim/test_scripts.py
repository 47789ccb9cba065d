"""scripts/render_gait.py runs end to end and writes its strip and animation."""
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio

ROOT = Path(__file__).resolve().parents[2]


def test_render_gait_writes_strips_and_animation(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / 'scripts' / 'render_gait.py'), '--gait', 'turn_right',
         '--repeats', '1', '--snapshots', '3', '--out', str(tmp_path)],
        capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 'success=True' in out.stdout
    strip = imageio.imread(tmp_path / 'strip_ceiling.png')
    assert strip.shape == (360, 3 * 480, 3)
    assert imageio.imread(tmp_path / 'strip_chase.png').shape == (360, 3 * 480, 3)
    assert len(imageio.mimread(tmp_path / 'anim.gif')) > 5
