"""Benchmarks and analyses of the project, outside the robot's packages: the
paper's MuJoCo comparison (gymnasium, stable-baselines3), Snapbot against
SAC, the ceiling of an open-loop path, and the speed of each part.

Each module runs as ``scripts/bench.sh MODULE [ARGS]`` (``python -m
snapbot_bench.MODULE`` in a shell that sourced ``scripts/env.sh``).
"""
from pathlib import Path

#: The checkout: results go under docs/, scratch runs under runs/.
ROOT = Path(__file__).resolve().parents[2]
#: The benchmark's own DLPG configs (bench/config).
CONFIG = ROOT / 'bench' / 'config'
