"""Process-level test harness for the node graph (the launch_testing pattern,
without launch, which is not on PyPI).

Nodes run as separate processes on a private ROS_DOMAIN_ID with discovery
kept on this host; readiness is waited for by topics, services and action
servers, never by sleeping; every process (and its children) is stopped by
PID at teardown, test failed or not.
"""
from harness.domain import claim_domain_id
from harness.processes import NodeProcess, ProcessGroup
from harness.ros_client import RosClient, WaitTimeout

__all__ = ['NodeProcess', 'ProcessGroup', 'RosClient', 'WaitTimeout', 'claim_domain_id']
