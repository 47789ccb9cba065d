"""Node settings, ROS-free: command-line overrides for the scripts, each
parameter's description from its YAML comments, and the ranges."""
import math

import pytest

from dlpg_learner.settings import LearnerSettings
from snapbot_driver.player import DriverSettings
from snapbot_episode.settings import RewardSettings
from snapbot_localizer.localizer import LocalizerSettings
from snapbot_ros.settings import parse_overrides, yaml_descriptions
from snapbot_sim.settings import SimConfig


def test_overrides_are_read_as_yaml_by_name():
    assert parse_overrides(['pose_rate=10', ' seed =3', 'friction_scale=[0.8, 1.2]', 'frame_id=floor',
                            'rest_hold=false']) == {
        'pose_rate': 10, 'seed': 3, 'friction_scale': [0.8, 1.2], 'frame_id': 'floor', 'rest_hold': False}
    assert parse_overrides(None) == {}


@pytest.mark.parametrize('item', ['pose_rate', '=10', ' =10'])
def test_an_override_without_a_name_and_a_value_is_refused_with_its_option(item):
    with pytest.raises(ValueError, match=f"--sim {item!r}: expected NAME=VALUE"):
        parse_overrides([item], '--sim')


def test_a_parameters_description_is_its_comments_above_beside_and_under_it(tmp_path):
    path = tmp_path / 'node.yaml'
    path.write_text('# the file\n/**:\n  ros__parameters:\n'
                    '    # --- a group ---\n    # of two lines\n    first: 1   # s\n'
                    '    second: 2  # beside\n               # and under\n'
                    '\n    third: 3\n    # above the fourth\n    fourth: x\n')
    assert yaml_descriptions(str(path)) == {
        'first': 'a group of two lines s', 'second': 'beside and under', 'third': '',
        'fourth': 'above the fourth'}


SETTINGS = [RewardSettings, LearnerSettings, SimConfig, LocalizerSettings, DriverSettings]


@pytest.mark.parametrize('cls', SETTINGS, ids=lambda c: c.__name__)
def test_every_parameter_is_documented_and_its_default_is_in_its_range(cls):
    """`ros2 param describe` explains every parameter: the YAML's comments."""
    described = cls.descriptions()
    assert {n for n in cls.types() if not described.get(n)} == set()
    defaults = cls.defaults()
    for name, (lo, hi) in cls.RANGES.items():
        assert cls.types()[name] in (int, float), name
        assert lo < hi and lo <= defaults[name] <= hi, (name, lo, hi, defaults[name])


@pytest.mark.parametrize('value, reason', [
    (1e308, r'pose_timeout must be in \[0.1, 600\], got 1e\+308'), (-1.0, r'must be in \[0.1, 600\], got -1.0'),
    (math.nan, 'pose_timeout must be a finite number, got nan'), (math.inf, 'must be a finite number')])
def test_a_value_outside_its_range_is_refused_with_the_range(value, reason):
    with pytest.raises(ValueError, match=reason):
        RewardSettings.from_values(pose_timeout=value)
    assert RewardSettings.from_values(pose_timeout=600.0).pose_timeout == 600.0
