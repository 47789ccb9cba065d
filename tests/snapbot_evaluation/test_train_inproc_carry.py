"""train_inproc --carry: an episode starts where the last one left the robot
only where the robot's reset would let it (upright, inside the workspace);
otherwise the sim's reset puts it back."""
import json
import subprocess
import sys

from snapbot_episode.settings import RewardSettings
from snapbot_evaluation.sim_io import SimIO
from snapbot_evaluation.train_inproc import in_place
from snapbot_sim.simulator import SnapbotSim


def test_in_place_means_upright_inside_the_workspace():
    reward, io = RewardSettings.from_values(), SimIO(SnapbotSim())
    x0, x1, y0, y1 = reward.workspace
    io.sim.reset(0.0, 0.0, 0.0)
    assert in_place(io, reward)
    io.sim.reset(x1 + 0.1, 0.0, 0.0)       # in view, past the workspace's edge
    assert not in_place(io, reward)


def test_carried_episodes_start_where_the_last_ended(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'snapbot_evaluation.train_inproc', str(tmp_path / 'run'),
                          '--carry', 'stance', '--stages', 'curriculum_1:50'],
                         capture_output=True, text=True, timeout=300, check=True).stdout
    update = json.loads(out.strip().splitlines()[-1])
    assert update['episodes'] == 50 and 0 < update['carried'] < 50   # the first and any put back are not
