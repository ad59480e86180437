"""Shared fixtures: the default vehicle and its Frenet prediction model."""
import pytest

from awoisv_ros.control.prediction_model import FrenetModel
from awoisv_ros.vehicle import VehicleParams


@pytest.fixture(scope="session")
def vehicle():
    return VehicleParams.default()


@pytest.fixture(scope="session")
def frenet_model(vehicle):
    return FrenetModel(vehicle)
