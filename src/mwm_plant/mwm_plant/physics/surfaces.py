"""Terrains: rolling resistance (thesis Table 4.5) and Burckhardt friction (Table 4.6).

Table 4.6 gives Burckhardt sets for seven road surfaces only; the off-road terrains of
Table 4.5 (field paths, grass, sand, mud) borrow the closest set, as the thesis itself did
for its field-path runs ("asphalt wet" with f_r = 0.05, Table A.1). The rolling resistance
of each terrain is the middle of its Table 4.5 range unless the thesis used another value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Burckhardt:
    c1: float
    c2: float
    c3: float

    def mu(self, slip: float) -> float:
        """Friction coefficient at longitudinal slip ``slip`` (eq. 4.32, odd in slip)."""
        s = min(abs(slip), 1.0)
        return math.copysign(self.c1 * (1.0 - math.exp(-self.c2 * s)) - self.c3 * s, slip)

    def peak(self) -> tuple[float, float]:
        """(slip, mu) at the maximum of the curve on 0 < s <= 1, from d(mu)/ds = 0."""
        if self.c3 <= 0.0:
            return 1.0, self.mu(1.0)
        s = math.log(self.c1 * self.c2 / self.c3) / self.c2
        s = min(max(s, 0.0), 1.0)
        return s, self.mu(s)


# Table 4.6 (Kiencke & Nielsen), verbatim.
BURCKHARDT: dict[str, Burckhardt] = {
    "asphalt_dry": Burckhardt(1.2801, 23.99, 0.52),
    "asphalt_wet": Burckhardt(0.857, 33.822, 0.347),
    "concrete_dry": Burckhardt(1.1973, 25.168, 0.5373),
    "cobblestone_dry": Burckhardt(1.3713, 6.4565, 0.6691),
    "cobblestone_wet": Burckhardt(0.4004, 33.7080, 0.1204),
    "snow": Burckhardt(0.1946, 94.129, 0.0646),
    "ice": Burckhardt(0.05, 306.39, 0.0),
}


@dataclass(frozen=True)
class Terrain:
    name: str
    friction: str  # key of BURCKHARDT
    rolling_resistance: float  # f_r [1]
    table_4_5_range: tuple[float, float]

    @property
    def burckhardt(self) -> Burckhardt:
        return BURCKHARDT[self.friction]


TERRAINS: dict[str, Terrain] = {
    t.name: t
    for t in (
        Terrain("asphalt_dry", "asphalt_dry", 0.015, (0.01, 0.02)),
        Terrain("asphalt_wet", "asphalt_wet", 0.015, (0.01, 0.02)),
        Terrain("concrete_dry", "concrete_dry", 0.02, (0.015, 0.025)),
        Terrain("cobblestone_dry", "cobblestone_dry", 0.025, (0.02, 0.03)),
        Terrain("cobblestone_wet", "cobblestone_wet", 0.025, (0.02, 0.03)),
        Terrain("snow", "snow", 0.25, (0.20, 0.30)),
        Terrain("ice", "ice", 0.0175, (0.01, 0.025)),
        # off-road: friction borrowed (see module doc); field_path_dry as thesis Table A.1
        Terrain("field_path_dry", "asphalt_wet", 0.05, (0.04, 0.15)),
        Terrain("field_path_wet", "cobblestone_wet", 0.14, (0.08, 0.20)),
        Terrain("grass", "cobblestone_wet", 0.115, (0.08, 0.15)),
        Terrain("sand", "snow", 0.225, (0.15, 0.30)),
        Terrain("mud", "snow", 0.30, (0.20, 0.40)),
    )
}

DEFAULT_TERRAIN = "field_path_dry"


def terrain(name: str) -> Terrain:
    try:
        return TERRAINS[name]
    except KeyError:
        raise ValueError(
            f"unknown surface '{name}'; known: {', '.join(sorted(TERRAINS))}"
        ) from None
