"""Truth-plant simulation (ROS-free): the vehicle the controllers are tested against."""
from __future__ import annotations

from .config import PlantConfig, default_plant_file
from .plant import PlantState, TireForces, TruthPlant
from .speed_control import SpeedController

__all__ = ["default_plant_file", "PlantConfig", "PlantState", "TireForces", "TruthPlant",
           "SpeedController"]
