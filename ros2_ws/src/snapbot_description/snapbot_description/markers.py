"""The ceiling camera's marker discs, read from the MJCF (mjcf/snapbot.xml):
the one place their size and placement on the torso are stated."""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache

from snapbot_description.joints import share_dir

COLOURS = ('yellow', 'blue')  # front, back


@dataclass(frozen=True)
class MarkerGeometry:
    """Discs on top of the torso, in the torso frame (x forward), metres."""

    yellow: tuple[float, float, float]  # centre of the front disc
    blue: tuple[float, float, float]    # centre of the back disc
    radius: float
    thickness: float

    @property
    def distance(self) -> float:
        """Between the two centres on the floor plane."""
        return math.dist(self.yellow[:2], self.blue[:2])


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split()]


@lru_cache(maxsize=None)
def marker_geometry() -> MarkerGeometry:
    root = ET.parse(share_dir('snapbot_description') / 'mjcf' / 'snapbot.xml').getroot()
    size = next(_floats(d.find('geom').get('size')) for d in root.iter('default') if d.get('class') == 'marker')
    pos = {}
    for colour in COLOURS:
        geom = next((g for g in root.iter('geom') if g.get('name') == f'marker_{colour}'), None)
        if geom is None or geom.get('class') != 'marker':
            raise ValueError(f'snapbot.xml: no geom marker_{colour} of class marker')
        pos[colour] = tuple(_floats(geom.get('pos')))
    return MarkerGeometry(pos['yellow'], pos['blue'], size[0], 2 * size[1])
