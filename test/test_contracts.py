"""Every implementation satisfies its contract (control.contracts), and there is one index layout."""
import numpy as np
import pytest

from awoisv_ros.control import CONTROLLER_NAMES, MpcConfig, layout, make_controller
from awoisv_ros.control.cmpc import ConventionalMpc
from awoisv_ros.control.contracts import Controller, ErrorEstimator, PredictionModel, QpBackend
from awoisv_ros.control.error_filter import FilteredError, IdentityEstimator


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
def test_every_controller_is_a_controller_with_its_model_and_qp(vehicle, name):
    ctrl = make_controller(name, vehicle, MpcConfig.from_yaml())
    assert isinstance(ctrl, Controller) and ctrl.name == name
    assert isinstance(ctrl.model, PredictionModel)
    if name != "nmpc":   # NMPC solves its NLP with casadi/ipopt, not a QP
        assert isinstance(ctrl.qp, QpBackend)
    if name in ("t-ltvmpc", "ft-ltvmpc"):
        assert isinstance(ctrl.estimator, ErrorEstimator)
        assert isinstance(ctrl.estimator, FilteredError if name == "ft-ltvmpc" else IdentityEstimator)


def test_identity_estimator_passes_the_error_through():
    e = np.arange(5.0)
    estimator = IdentityEstimator()
    estimator.predict(np.eye(5), np.ones(5))
    assert estimator.update(e, np.eye(5)) is e and estimator.correct(e) is e


def test_the_layout_is_the_one_the_model_and_the_types_use(frenet_model):
    from awoisv_ros.control.types import MeasuredState
    state = MeasuredState(1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    x = state.as_array()
    assert [x[i] for i in (layout.S, layout.D, layout.E_PSI, layout.BETA, layout.R)] == [1, 2, 3, 4, 5]
    assert layout.NX == x.size == frenet_model.f(x * 0, np.zeros(layout.NU), 0.0, 1.0).size
    assert ConventionalMpc.name == "cmpc" and len(layout.STATE_NAMES) == layout.NX
