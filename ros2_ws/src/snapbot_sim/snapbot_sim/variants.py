"""Named robots that are not the model (config/variants.yaml): sim parameters
that stand for a user's Snapbot as it differs from the MJCF, held out of
training. ROS-free; the evaluator and train_sim.sh read them."""
from __future__ import annotations

from pathlib import Path

import yaml

from snapbot_description.joints import share_dir
from snapbot_sim.settings import SimConfig


def variants_file() -> Path:
    return Path(share_dir('snapbot_sim')) / 'config' / 'variants.yaml'


def load_variants() -> dict[str, dict]:
    """{name: {'why': str, 'params': {sim parameter: value}}}, each checked against SimConfig."""
    raw = yaml.safe_load(variants_file().read_text())['variants']
    out = {}
    for name, entry in raw.items():
        params = {k: v for k, v in entry.items() if k != 'why'}
        SimConfig.from_values(params)  # ValueError: a typo or a value the sim refuses
        out[name] = {'why': entry['why'], 'params': params}
    return out


def variant(name: str, known: dict[str, dict] | None = None) -> dict:
    """One variant's sim parameters (of `known`, default load_variants());
    ValueError names the known ones."""
    known = load_variants() if known is None else known
    if name not in known:
        raise ValueError(f'unknown robot variant {name!r}; known: {", ".join(known)}')
    return known[name]['params']


def as_ros_params(params: dict) -> list[str]:
    """NAME:=VALUE for each parameter, as `-p` and --sim-param take them."""
    def text(v):
        return '[' + ', '.join(map(str, v)) + ']' if isinstance(v, (list, tuple)) else str(v)
    return [f'{k}:={text(v)}' for k, v in params.items()]


def main(argv: list[str] | None = None) -> int:
    """python -m snapbot_sim.variants NAME: its sim parameters, one NAME:=VALUE a line."""
    import sys
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print(f'usage: python -m snapbot_sim.variants NAME (one of: {", ".join(load_variants())})', file=sys.stderr)
        return 2
    try:
        print('\n'.join(as_ros_params(variant(args[0]))))
    except ValueError as e:
        print(f'variants: {e}', file=sys.stderr)
        return 2
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
