"""Path-tracking controllers (ROS-free). `make_controller(name, vehicle, config)` builds any of
ltvmpc, t-ltvmpc, ft-ltvmpc, nmpc, cmpc behind the same `step(measured, reference) -> Command`."""
from __future__ import annotations

from typing import TYPE_CHECKING

from ..vehicle import VehicleParams
from .config import CONTROLLER_NAMES, MpcConfig
from .types import Command, MeasuredState, Reference, SolveStatus

if TYPE_CHECKING:
    from .contracts import Controller


def make_controller(name: str, vehicle: VehicleParams, config: MpcConfig | None = None) -> Controller:
    """Controller by name; raises ValueError for an unknown name."""
    from .ltvmpc import LtvMpc
    from .tube_mpc import FilteredTubeLtvMpc, TubeLtvMpc

    classes = {"ltvmpc": LtvMpc, "t-ltvmpc": TubeLtvMpc, "ft-ltvmpc": FilteredTubeLtvMpc}
    if name == "nmpc":
        from .nmpc import Nmpc
        classes["nmpc"] = Nmpc
    elif name == "cmpc":
        from .cmpc import ConventionalMpc
        classes["cmpc"] = ConventionalMpc
    if name not in CONTROLLER_NAMES:
        raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CONTROLLER_NAMES)}")
    cfg = (config or MpcConfig()).replace(controller=name)
    return classes[name](vehicle, cfg)


__all__ = ["make_controller", "MpcConfig", "Command", "MeasuredState", "Reference", "SolveStatus",
           "CONTROLLER_NAMES"]
