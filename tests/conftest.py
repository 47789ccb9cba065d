"""Fixtures shared by every test. Integration tests use `procs` to start nodes
as processes and `ros` to talk to them over real DDS on a private domain."""
from __future__ import annotations

import pytest

from harness.domain import isolate_ros_environment


def pytest_configure(config):
    # Before anything creates a ROS context: children inherit the environment.
    domain = isolate_ros_environment()
    config.stash['ros_domain_id'] = domain


def pytest_report_header(config):
    return f"ROS_DOMAIN_ID={config.stash.get('ros_domain_id', '?')} (localhost discovery)"


@pytest.fixture(scope='session')
def ros_context():
    from harness.ros_client import init_context
    context = init_context()
    yield context
    context.try_shutdown()


@pytest.fixture
def procs(tmp_path):
    """Start workspace nodes: procs.launch(pkg, exe, params={...}); all are
    stopped at teardown. A node that died during a wait fails the test, and so
    does one that ended badly (a crash, a traceback on shutdown, a non-zero
    exit the test did not declare in `expected_codes`, a need for SIGKILL)."""
    from harness.processes import ProcessGroup
    group = ProcessGroup(tmp_path)
    yield group
    group.stop_all()
    bad = group.bad_exits()
    if bad:
        pytest.fail('node(s) ended badly:\n' + '\n'.join(bad), pytrace=False)


@pytest.fixture
def ros(ros_context, procs):
    """A client node on the test's domain (see harness.ros_client.RosClient)."""
    from harness.ros_client import RosClient
    client = RosClient(ros_context, procs)
    yield client
    client.destroy()
