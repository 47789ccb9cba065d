"""DDS stays on this host and one domain unless the user asks for the network:
what scripts/env.sh (sourced by every start script) and run_node.sh set."""
import os
import subprocess
from pathlib import Path
from xml.etree import ElementTree

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHOW = 'echo "$ROS_DOMAIN_ID $ROS_AUTOMATIC_DISCOVERY_RANGE ${ROS_STATIC_PEERS-none}"'


def dds_env(script: str, **env) -> list[str]:
    base = {k: v for k, v in os.environ.items()
            if k not in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS', 'SNAPBOT_NETWORK')}
    out = subprocess.run(['bash', '-c', script], env={**base, **env}, capture_output=True, text=True,
                         timeout=60, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


@pytest.mark.parametrize('env, expected', [
    ({}, ['0', 'LOCALHOST', 'none']),
    # A lab-wide setting or stray peers do not open the robot to the network ...
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_STATIC_PEERS': '10.0.0.7'}, ['0', 'LOCALHOST', 'none']),
    # ... the user's own domain is kept ...
    ({'ROS_DOMAIN_ID': '23'}, ['23', 'LOCALHOST', 'none']),
    # ... and the network is opened only when asked for.
    ({'SNAPBOT_NETWORK': '1', 'ROS_STATIC_PEERS': '10.0.0.7'}, ['0', 'SUBNET', '10.0.0.7']),
])
def test_env_sh_keeps_discovery_on_this_host_unless_asked(env, expected):
    assert dds_env(f'source scripts/env.sh && {SHOW}', **env) == expected


def test_run_node_network_option_opens_the_subnet(tmp_path):
    # run_node.sh execs the node; a stand-in package prefix shows the environment it gets.
    exe = tmp_path / 'ros2_ws' / 'install' / 'pkg' / 'lib' / 'pkg' / 'show'
    exe.parent.mkdir(parents=True)
    exe.write_text(f'#!/usr/bin/env bash\n{SHOW}\n')
    exe.chmod(0o755)
    (tmp_path / 'scripts').mkdir()
    for name in ('run_node.sh', 'env.sh'):
        (tmp_path / 'scripts' / name).write_text((ROOT / 'scripts' / name).read_text())
    (tmp_path / '.venv').symlink_to(ROOT / '.venv')
    run = f'bash {tmp_path}/scripts/run_node.sh'
    assert dds_env(f'{run} pkg show') == ['0', 'LOCALHOST', 'none']
    assert dds_env(f'{run} --network pkg show') == ['0', 'SUBNET', 'none']


def test_the_harness_keeps_tests_on_this_host():
    # conftest.py isolated this run before anything started.
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 'ROS_STATIC_PEERS' not in os.environ and 'SNAPBOT_NETWORK' not in os.environ
    assert 1 <= int(os.environ['ROS_DOMAIN_ID']) <= 100


def test_env_sh_gives_reliable_writers_a_fast_heartbeat():
    """A reader that stalled long enough to overflow its shared-memory queue gets
    what it missed at the writer's next heartbeat: 0.1 s, not Fast DDS's 3 s."""
    profile = ROOT / 'scripts' / 'fastdds.xml'
    show = 'echo "$FASTRTPS_DEFAULT_PROFILES_FILE"'
    assert dds_env(f'unset FASTRTPS_DEFAULT_PROFILES_FILE; source scripts/env.sh && {show}') == [str(profile)]
    assert dds_env(f'source scripts/env.sh && {show}', FASTRTPS_DEFAULT_PROFILES_FILE='/mine.xml') == ['/mine.xml']
    ns = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    writer = ElementTree.parse(profile).getroot().find('f:data_writer', ns)
    assert writer.get('is_default_profile') == 'true'
    period = writer.find('f:times/f:heartbeatPeriod', ns)
    assert int(period.find('f:sec', ns).text) + int(period.find('f:nanosec', ns).text) * 1e-9 == 0.1
    # Fast DDS takes the file: a node and a reliable publisher start without an XML error.
    node = ('import rclpy; rclpy.init(); n = rclpy.create_node("xml_check"); '
            'n.create_publisher(__import__("std_msgs.msg").msg.String, "x", 10); n.destroy_node(); rclpy.shutdown()')
    out = subprocess.run(['bash', '-c', f'source scripts/env.sh && python -c \'{node}\''], capture_output=True,
                         text=True, timeout=60, cwd=ROOT, env={**os.environ, 'FASTRTPS_DEFAULT_PROFILES_FILE': str(profile)})
    assert out.returncode == 0 and 'XMLPARSER' not in out.stderr and 'rror' not in out.stderr, out.stderr
