"""Still water in a tank (walls left, right and below; open above):
p = rho0 g (H - y) is the exact answer."""
from __future__ import annotations

from psph.cases.geometry import CaseSetup, tank_with_water
from psph.config import Config

DESCRIPTION = "still water column in a tank; check p = rho0 g (H - y)"

DEFAULTS = {
    "tank": {"width": 1.0, "height": 1.2, "water_width": 1.0, "water_depth": 1.0},
    "numerics": {"dx": 0.025},
    "run": {"end_time": 2.0},
    "output": {"interval": 0.1},
}


def check(cfg: Config) -> None:
    """Nothing beyond the config's own rules (psph.config)."""


def build(cfg: Config) -> CaseSetup:
    return tank_with_water(cfg, (0.0, cfg.tank.water_width), cfg.tank.water_depth)
