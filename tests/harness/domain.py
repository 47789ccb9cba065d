"""A ROS_DOMAIN_ID no other test run on this machine is using."""
from __future__ import annotations

import fcntl
import os

_held = []  # open lock files, kept for the life of the process


def claim_domain_id(first: int = 1, last: int = 100) -> int:
    """Lock /tmp/snapbot-ros-domain-N.lock for the first free N and return N.

    Parallel test runs (developers, CI) on one host would otherwise see each
    other's nodes. The lock goes away with the process.
    """
    for n in range(first, last + 1):
        f = open(f'/tmp/snapbot-ros-domain-{n}.lock', 'w')
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _held.append(f)
        return n
    raise RuntimeError(f'no free ROS_DOMAIN_ID in {first}..{last}')


def isolate_ros_environment() -> int:
    """Private domain, localhost-only discovery, for this process and its children."""
    domain = claim_domain_id()
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.pop('ROS_STATIC_PEERS', None)
    os.environ.pop('SNAPBOT_NETWORK', None)   # scripts started by tests keep to this host too
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    os.environ['PYTHONUNBUFFERED'] = '1'
    return domain
