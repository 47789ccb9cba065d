"""Command-line overrides for the scripts (snapbot_ros.params.parse_overrides)."""
import pytest

from snapbot_ros.params import parse_overrides


def test_overrides_are_read_as_yaml_by_name():
    assert parse_overrides(['pose_rate=10', ' seed =3', 'friction_scale=[0.8, 1.2]', 'frame_id=floor',
                            'rest_hold=false']) == {
        'pose_rate': 10, 'seed': 3, 'friction_scale': [0.8, 1.2], 'frame_id': 'floor', 'rest_hold': False}
    assert parse_overrides(None) == {}


@pytest.mark.parametrize('item', ['pose_rate', '=10', ' =10'])
def test_an_override_without_a_name_and_a_value_is_refused_with_its_option(item):
    with pytest.raises(ValueError, match=f"--sim {item!r}: expected NAME=VALUE"):
        parse_overrides([item], '--sim')
