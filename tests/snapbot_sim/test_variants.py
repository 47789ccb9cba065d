"""Robots that are not the model (snapbot_sim config/variants.yaml): the plant
builds each as its parameters say, and they stay out of training's draw."""
import numpy as np
import pytest
import yaml

from snapbot_description import load_joint_table
from snapbot_description.joints import share_dir
from snapbot_sim.plant import SnapbotPlant
from snapbot_sim.settings import SimConfig
from snapbot_sim.variants import load_variants, variant

TABLE = load_joint_table()
TRAINING = yaml.safe_load((share_dir('snapbot_sim') / 'config' / 'training.yaml').read_text())
TRAINING = TRAINING['/**']['ros__parameters']


def test_the_robots_differences_change_the_model_as_their_names_say():
    nominal = SnapbotPlant()
    m0, act, dof, torso = nominal.model, nominal._act, nominal._vadr, nominal._torso
    p = SnapbotPlant(servo_torque_scale=0.5, servo_gain_scale=0.8, joint_friction_scale=3.0,
                     com_offset=[0.01, -0.02])
    m = p.model
    np.testing.assert_allclose(m.actuator_forcerange[act, 1], 0.5 * TABLE.effort)
    np.testing.assert_allclose(m.actuator_gainprm[act, 0], 0.4 * m0.actuator_gainprm[act, 0])
    np.testing.assert_allclose(m.actuator_biasprm[act, 1], -m.actuator_gainprm[act, 0])
    np.testing.assert_allclose(m.dof_frictionloss[dof], 3.0 * m0.dof_frictionloss[dof])
    np.testing.assert_allclose(m.body_ipos[torso], m0.body_ipos[torso] + [0.01, -0.02, 0.0])
    np.testing.assert_array_equal(m.dof_damping, m0.dof_damping)   # the motor's torque-speed slope stays


def test_weaker_servos_lift_the_robot_less_far():
    """Every servo's torque halved: pressed down, the hips lift the torso less."""
    heights = []
    for scale in (1.0, 0.5):
        p = SnapbotPlant(servo_torque_scale=scale)
        p.set_command(TABLE.clip(TABLE.home + np.where(np.arange(len(TABLE)) % 2 == 0, 0.6, 0.0)))
        p.advance(1000)
        heights.append(p.data.xpos[p._torso, 2])
        assert np.all(p.servo_load() <= scale + 1e-6)   # load: of the model's stall torque
    assert heights[1] < heights[0] - 0.002, heights


def test_every_variant_builds_and_lies_outside_what_training_draws():
    variants = load_variants()
    assert len(variants) >= 8
    defaults = SimConfig.from_values().as_dict()
    for name, v in variants.items():
        params = v['params']
        assert params and v['why'], name
        assert any(defaults[k] != val for k, val in params.items()), f'{name} is the model'
        assert not (set(params) - {'friction_scale', 'mass_scale'}) & set(TRAINING), name   # never drawn
        f = params.get('friction_scale')
        if f:   # training draws the floor from [lo, hi]: a variant's floor is outside it
            lo, hi = TRAINING['friction_scale']
            assert f[0] == f[1] and not lo <= f[0] <= hi, name
        if params.get('mass_scale'):
            assert params['mass_scale'] != TRAINING['mass_scale'], name
        SnapbotPlant(**params)


def test_an_unknown_variant_names_the_known_ones():
    with pytest.raises(ValueError, match="unknown robot variant 'nope'; known: battery_low"):
        variant('nope')


def test_the_supply_scales_the_servos_from_what_the_robot_was_built_with():
    """A battery running down (snapbot_sim's servo bus sets it from the emulated
    battery): torque and gain follow the voltage, on top of the robot's own
    differences, and never compound."""
    p = SnapbotPlant(servo_torque_scale=0.8)
    built = p.model.actuator_gainprm[p._act, 0].copy()
    for scale in (0.9, 0.7, 0.9):
        p.set_supply(scale)
    np.testing.assert_allclose(p.model.actuator_forcerange[p._act, 1], 0.9 * 0.8 * TABLE.effort)
    np.testing.assert_allclose(p.model.actuator_gainprm[p._act, 0], 0.9 * built)
    with pytest.raises(ValueError, match='supply scale'):
        p.set_supply(0.0)
