"""Guards of the per-cycle speed tricks (awoisv_ros/nodes/hot_path.py): a refilled message that
someone kept is not refilled, and the model's evaluation buffers refuse a second concurrent call."""
import threading

import numpy as np
import pytest

from awoisv_ros.control.prediction_model import FrenetModel

X, U = np.array([0.0, 0.1, 0.05, 0.01, 0.02]), np.array([0.02, 0.1])


def test_a_kept_message_is_not_refilled():
    pytest.importorskip("rclpy")
    from geometry_msgs.msg import Vector3Stamped

    from awoisv_ros.nodes import conversions as cv
    from awoisv_ros.nodes.hot_path import REFILL_SKIPPED, reusable

    class Node:
        msg = None

    node = Node()   # (no assert on node.msg itself: pytest's assertion rewriting keeps references)
    node.msg = cv.vector3_msg(cv.stamp_from_ns(1), 1.0, 2.0, 0.0, reuse=reusable(node.msg))
    first = node.msg
    refused = reusable(node.msg) is None           # `first` keeps it
    skipped = REFILL_SKIPPED[0]
    node.msg = cv.vector3_msg(cv.stamp_from_ns(2), 3.0, 4.0, 0.0, reuse=reusable(node.msg))
    new_object = node.msg is not first
    assert refused and skipped >= 1 and new_object
    assert (first.vector.x, first.vector.y) == (1.0, 2.0)   # the kept message is unchanged
    del first
    refilled = reusable(node.msg) is node.msg       # nobody else holds it now
    is_message = isinstance(node.msg, Vector3Stamped)
    assert refilled and is_message and REFILL_SKIPPED[0] == skipped + 1


def test_model_buffers_refuse_a_reentrant_call(vehicle):
    model = FrenetModel(vehicle)
    expected = model.f(X, U, 0.01, 5.0)
    inner = model._rhs_eval
    errors = []

    def reenter():
        try:
            model.linearize_point(X, U, 0.01, 5.0)
        except RuntimeError as exc:
            errors.append(str(exc))
        inner()

    model._rhs_eval = reenter
    np.testing.assert_array_equal(model.f(X, U, 0.01, 5.0), expected)   # the outer call is unharmed
    assert errors and "in use" in errors[0]
    model._rhs_eval = inner
    np.testing.assert_array_equal(model.f(X, U, 0.01, 5.0), expected)   # and the guard released


@pytest.mark.parametrize("method", ["linearize_point", "linearize_affine"])
def test_model_buffers_refuse_a_second_thread_while_one_evaluates(vehicle, method):
    model = FrenetModel(vehicle)
    inner, inside, release = model._point_eval, threading.Event(), threading.Event()

    def slow():
        inside.set()
        assert release.wait(60)
        inner()

    model._point_eval = slow
    worker = threading.Thread(target=getattr(model, method), args=(X, U, 0.01, 5.0))
    worker.start()
    assert inside.wait(60)
    with pytest.raises(RuntimeError, match="in use"):
        model.f(X, U, 0.01, 5.0)
    release.set()
    worker.join(60)
    model._point_eval = inner
    assert model.linearize_point(X, U, 0.01, 5.0)[0].shape == (5,)
    assert model.linearize_affine(X, U, 0.01, 5.0)[3].shape == (vehicle.n_wheels, 2)   # guard released
