"""Node defaults from a package's config/ YAML: the one place they live.

Files are in the ros__parameters form that `--ros-args --params-file` reads,
so the same file documents the defaults and overrides them on a robot.
"""
from __future__ import annotations

from pathlib import Path

import yaml

from snapbot_description.joints import share_dir


def node_defaults(package: str, filename: str) -> dict:
    """The ros__parameters of the first node section of PACKAGE/config/FILENAME."""
    path = Path(share_dir(package)) / 'config' / filename
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    for section in data.values():
        if isinstance(section, dict) and 'ros__parameters' in section:
            return dict(section['ros__parameters'])
    raise ValueError(f'{path}: no ros__parameters section')
