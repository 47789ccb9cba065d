"""The plant (physics, servos, reset, state) runs on its own settings, and the
runtime around it (SnapbotSim) steps it exactly as the plant steps itself."""
import dataclasses

import numpy as np

from snapbot_sim.plant import SnapbotPlant
from snapbot_sim.settings import PlantSettings, SimConfig
from snapbot_sim.simulator import SnapbotSim


def plant_settings(**changes) -> PlantSettings:
    config = SimConfig.from_values(changes)
    return PlantSettings(**{f.name: getattr(config, f.name) for f in dataclasses.fields(PlantSettings)})


def test_the_plant_needs_no_pacing_or_node_settings():
    plant = SnapbotPlant(plant_settings(reset_noise=0.05, seed=3))
    assert not hasattr(plant.config, 'real_time_factor') and not hasattr(plant.config, 'pose_rate')
    q0 = plant.joint_state()[0]
    plant.set_command(plant.table.home + 0.3)
    plant.advance(250)
    assert np.max(np.abs(plant.joint_state()[0] - q0)) > 0.2  # the servos moved towards the goal


def test_the_runtime_steps_the_plant_bit_for_bit():
    """SnapbotSim.step (chunked, paced) against SnapbotPlant.advance: the same
    goal from the same reset gives the same state, to the bit."""
    plant = SnapbotPlant(plant_settings(reset_noise=0.05, seed=3))
    sim = SnapbotSim(reset_noise=0.05, seed=3, real_time_factor=0.0)
    sim.add_observer(0.05, lambda s: None)  # cuts the runtime's steps into chunks
    for robot in (plant, sim):
        robot.reset(x=0.1, yaw=0.4)
        robot.set_command(robot.table.home + np.linspace(-0.4, 0.4, len(robot.table)))
    plant.advance(777)
    sim.step(777)
    np.testing.assert_array_equal(plant.data.qpos, sim.data.qpos)
    np.testing.assert_array_equal(plant.data.qvel, sim.data.qvel)
    assert plant.body_pose() == sim.body_pose()
