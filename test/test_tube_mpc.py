"""T-LTVMPC / FT-LTVMPC specifics: integral action against a constant model mismatch, its
anti-windup, and its standstill freeze."""
import numpy as np
import pytest
from ideal_loop import run_ideal_loop

from awoisv_ros.control import MpcConfig, make_controller
from awoisv_ros.control.tube import Z

# the integral action on the paper's tube (no nominal correction, which also reduces the offset:
# test_nominal_correction_reduces_the_offset_of_the_plain_tube)
PAPER_TUBE = {"nominal_correction_time": 0.0}
PLAIN = MpcConfig.from_yaml(feedback_integral_weight=(0.0, 0.0), **PAPER_TUBE)
INTEGRAL = MpcConfig.from_yaml(**PAPER_TUBE)                          # the default: leaky d integrator
PURE = MpcConfig.from_yaml(integral_leak_time=0.0, **PAPER_TUBE)      # pure d integrator


class InputOffsetModel:
    """The controller's Frenet model driven with (theta_R, beta_R) + offset: a plant that needs
    other inputs than the controller believes, for the same motion."""

    def __init__(self, model, offset):
        self.model, self.offset = model, np.asarray(offset, dtype=float)

    def f(self, x, u, kappa, v):
        return self.model.f(x, np.asarray(u) + self.offset, kappa, v)


def _zero(s):
    return np.zeros_like(np.asarray(s, dtype=float))


@pytest.mark.parametrize("name", ["t-ltvmpc", "ft-ltvmpc"])
def test_integral_action_reduces_the_lateral_offset_of_a_mismatched_plant(vehicle, frenet_model, name):
    plant = InputOffsetModel(frenet_model, [0.0, 0.03])  # 1.7 deg of crab the controller does not know
    offsets = {}
    for label, cfg in (("plain", PLAIN), ("leaky", INTEGRAL), ("pure", PURE)):
        states, cmds = run_ideal_loop(make_controller(name, vehicle, cfg), plant, 1200, 5.0, _zero, _zero,
                                      [0.0, 0.0, 0.0, 0.0, 0.0])
        offsets[label] = np.abs(states[-250:, 1]).mean()   # last 5 s
        assert all(c.solved for c in cmds)
    assert offsets["plain"] > 0.1                            # m: the plain tube settles off the path
    assert offsets["pure"] < 0.05 * offsets["plain"]         # a pure integrator removes it (here: within 24 s)
    assert offsets["leaky"] < 0.7 * offsets["plain"]         # the leaky one reduces it


@pytest.mark.parametrize("name", ["t-ltvmpc", "ft-ltvmpc"])
def test_nominal_correction_reduces_the_offset_of_the_plain_tube(vehicle, frenet_model, name):
    """The default nominal correction (T_c = 0.1 s) pulls x_bar towards the measurement, so the
    plan starts nearer the plant and a constant mismatch leaves a smaller offset than in the
    paper's tube, without integral action in either."""
    plant = InputOffsetModel(frenet_model, [0.0, 0.03])
    offsets = {}
    for t_c in (0.0, MpcConfig().nominal_correction_time):
        cfg = MpcConfig.from_yaml(feedback_integral_weight=(0.0, 0.0), nominal_correction_time=t_c)
        states, _ = run_ideal_loop(make_controller(name, vehicle, cfg), plant, 1200, 5.0, _zero, _zero,
                                   [0.0, 0.0, 0.0, 0.0, 0.0])
        offsets[t_c] = np.abs(states[-250:, 1]).mean()   # last 5 s
    assert offsets[0.1] < 0.5 * offsets[0.0]   # measured: 0.067 against 0.21 m for both


def test_integral_windup_is_limited(vehicle, frenet_model):
    """Pure integrator, no re-centring, a mismatch larger than the limit can compensate: without
    the clamp |K_i z| grows past the limit, with it it stops at the limit."""
    plant = InputOffsetModel(frenet_model, [0.0, 0.3])
    peaks = {}
    for limit in (0.02, 10.0):   # 10 rad (the range maximum): far above any |K_i z| here, no clamp
        cfg = MpcConfig.from_yaml(integral_limit=limit, integral_leak_time=0.0, tube_reset_factor=1e6, **PAPER_TUBE)
        ctrl = make_controller("t-ltvmpc", vehicle, cfg)
        peak = []
        original = ctrl._feedback

        def feedback(x, ctrl=ctrl, original=original, peak=peak):
            out = original(x)
            peak.append(float(np.max(np.abs(ctrl.gain[:, Z] @ ctrl.z))))
            return out

        ctrl._feedback = feedback
        run_ideal_loop(ctrl, plant, 300, 5.0, _zero, _zero, [0.0, 0.0, 0.0, 0.0, 0.0])
        peaks[limit] = max(peak)
    assert peaks[10.0] > 0.02                     # the clamp has something to do here
    assert peaks[0.02] == pytest.approx(0.02, rel=1e-9)


def test_no_integration_at_standstill(vehicle, frenet_model):
    ctrl = make_controller("t-ltvmpc", vehicle, INTEGRAL)
    run_ideal_loop(ctrl, frenet_model, 50, 0.0, _zero, _zero, [0.0, 0.3, 0.05, 0.0, 0.0])
    assert np.all(ctrl.z == 0.0)
