"""Truth-plant simulation (ROS-free): the vehicle the controllers are tested against."""
from .config import DEFAULT_PLANT_FILE, PlantConfig
from .plant import PlantState, TireForces, TruthPlant
from .speed_control import SpeedController

__all__ = ["DEFAULT_PLANT_FILE", "PlantConfig", "PlantState", "TireForces", "TruthPlant",
           "SpeedController"]
