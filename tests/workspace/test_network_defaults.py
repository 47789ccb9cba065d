"""DDS stays on this host and one domain unless the user asks for the network:
what scripts/env.sh (sourced by every start script) and run_node.sh set."""
import os
import subprocess
from pathlib import Path
from xml.etree import ElementTree

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHOW = 'echo "$ROS_DOMAIN_ID $ROS_AUTOMATIC_DISCOVERY_RANGE ${ROS_STATIC_PEERS-none}"'


PROFILE, NETWORK_PROFILE = ROOT / 'scripts' / 'fastdds.xml', ROOT / 'scripts' / 'fastdds-network.xml'
NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}


def run_bash(script: str, **env) -> subprocess.CompletedProcess:
    base = {k: v for k, v in os.environ.items()
            if k not in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_STATIC_PEERS', 'SNAPBOT_NETWORK',
                         'FASTRTPS_DEFAULT_PROFILES_FILE', 'SNAPBOT_DOMAIN_DEFAULTED')}
    return subprocess.run(['bash', '-c', script], env={**base, **env}, capture_output=True, text=True,
                          timeout=60, cwd=ROOT)


def dds_env(script: str, **env) -> list[str]:
    out = run_bash(script, **env)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


@pytest.mark.parametrize('env, expected', [
    ({}, ['0', 'LOCALHOST', 'none']),
    # A lab-wide setting or stray peers do not open the robot to the network ...
    ({'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET', 'ROS_STATIC_PEERS': '10.0.0.7'}, ['0', 'LOCALHOST', 'none']),
    # ... the user's own domain is kept ...
    ({'ROS_DOMAIN_ID': '23'}, ['23', 'LOCALHOST', 'none']),
    # ... and the network is opened only when asked for, on a domain of the user's.
    ({'SNAPBOT_NETWORK': '1', 'ROS_STATIC_PEERS': '10.0.0.7', 'ROS_DOMAIN_ID': '37'}, ['37', 'SUBNET', '10.0.0.7']),
])
def test_env_sh_keeps_discovery_on_this_host_unless_asked(env, expected):
    assert dds_env(f'source scripts/env.sh && {SHOW}', **env) == expected


def test_the_network_without_a_domain_of_ones_own_is_refused_and_the_default_is_named():
    out = run_bash(f'source scripts/env.sh && {SHOW}', SNAPBOT_NETWORK='1')
    assert out.returncode == 2 and out.stdout == ''
    assert 'ROS_DOMAIN_ID' in out.stderr and len(out.stderr.strip().splitlines()) == 1, out.stderr
    # On this host the default is taken, and flagged for the start scripts to say so.
    assert dds_env('source scripts/env.sh && echo "$ROS_DOMAIN_ID ${SNAPBOT_DOMAIN_DEFAULTED-}"') == ['0', '1']
    assert dds_env('source scripts/env.sh && echo "$ROS_DOMAIN_ID ${SNAPBOT_DOMAIN_DEFAULTED-}"',
                   ROS_DOMAIN_ID='23') == ['23']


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
    assert dds_env(f'{run} --network pkg show', ROS_DOMAIN_ID='37') == ['37', 'SUBNET', 'none']
    refused = run_bash(f'{run} --network pkg show')
    assert refused.returncode == 2 and refused.stdout == '', refused


def test_the_harness_keeps_tests_on_this_host():
    # conftest.py isolated this run before anything started.
    assert os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'LOCALHOST'
    assert 'ROS_STATIC_PEERS' not in os.environ and 'SNAPBOT_NETWORK' not in os.environ
    assert 1 <= int(os.environ['ROS_DOMAIN_ID']) <= 100


def test_env_sh_picks_the_profile_with_the_range_and_keeps_a_users_own():
    show = 'echo "$FASTRTPS_DEFAULT_PROFILES_FILE"'
    assert dds_env(f'source scripts/env.sh && {show}') == [str(PROFILE)]
    assert dds_env(f'source scripts/env.sh && {show}', SNAPBOT_NETWORK='1', ROS_DOMAIN_ID='37') == [str(NETWORK_PROFILE)]
    # A shell that sourced env.sh before, then asks for the network: ours are swapped ...
    assert dds_env(f'source scripts/env.sh && SNAPBOT_NETWORK=1 ROS_DOMAIN_ID=37 && source scripts/env.sh && {show}') \
        == [str(NETWORK_PROFILE)]
    # ... anyone else's is kept.
    assert dds_env(f'source scripts/env.sh && {show}', FASTRTPS_DEFAULT_PROFILES_FILE='/mine.xml') == ['/mine.xml']


def seconds(element) -> float:
    return int(element.find('f:sec', NS).text) + int(element.find('f:nanosec', NS).text) * 1e-9


@pytest.mark.parametrize('profile', [PROFILE, NETWORK_PROFILE])
def test_both_profiles_give_a_fast_heartbeat_and_a_long_lease(profile):
    """A reader that stalled long enough to overflow its shared-memory queue gets
    what it missed at the writer's next heartbeat: 0.1 s, not Fast DDS's 3 s; a
    participant silent for under a minute is not dropped (docs/graph.md, faults)."""
    root = ElementTree.parse(profile).getroot()
    writer, participant = root.find('f:data_writer', NS), root.find('f:participant', NS)
    assert writer.get('is_default_profile') == 'true' and participant.get('is_default_profile') == 'true'
    assert seconds(writer.find('f:times/f:heartbeatPeriod', NS)) == 0.1
    assert seconds(participant.find('f:rtps/f:builtin/f:discovery_config/f:leaseDuration', NS)) == 60
    # Only the default one replaces Fast DDS's transports.
    assert (participant.find('f:rtps/f:useBuiltinTransports', NS) is not None) == (profile == PROFILE)


def udp_binds(pid: int) -> list[tuple[str, int]]:
    """(address, port) of every UDP socket the process holds, from /proc (no ss needed)."""
    inodes = set()
    for fd in Path(f'/proc/{pid}/fd').iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(target[8:-1])
    binds = []
    for line in Path(f'/proc/{pid}/net/udp').read_text().splitlines()[1:]:
        fields = line.split()
        if fields[9] in inodes:
            addr, port = fields[1].split(':')
            binds.append(('.'.join(str(b) for b in reversed(bytes.fromhex(addr))), int(port, 16)))
    return binds


NODE = ('import rclpy, std_msgs.msg, sys; rclpy.init(); n = rclpy.create_node("xml_check"); '
        'n.create_publisher(std_msgs.msg.String, "x", 10); print("up", flush=True); sys.stdin.read()')


@pytest.mark.parametrize('network', [False, True])
def test_a_node_listens_on_loopback_only_unless_the_network_is_asked_for(network):
    """The domain's ports (Fast DDS: 7400 + 250 x domain and up) bind 127.0.0.1 by
    default, 0.0.0.0 with --network. The profile loads without an XML error."""
    domain = int(os.environ['ROS_DOMAIN_ID'])
    env = {'ROS_DOMAIN_ID': str(domain), **({'SNAPBOT_NETWORK': '1'} if network else {})}
    base = {k: v for k, v in os.environ.items() if k not in ('SNAPBOT_NETWORK', 'FASTRTPS_DEFAULT_PROFILES_FILE')}
    node = subprocess.Popen(['bash', '-c', f"source scripts/env.sh && exec python -c '{NODE}'"], cwd=ROOT,
                            env={**base, **env}, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert node.stdout.readline().strip() == 'up'
        first = 7400 + 250 * domain
        on_domain = {a for a, port in udp_binds(node.pid) if first <= port < first + 250}
    finally:
        _, err = node.communicate('', timeout=30)
    assert 'XMLPARSER' not in err and 'rror' not in err, err
    assert on_domain == ({'0.0.0.0'} if network else {'127.0.0.1'})
