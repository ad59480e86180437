"""The compiled truth-plant kernel (sim/fast_rhs.py) against the Python reference (TruthPlant._rhs):
agreement to 1e-9 on random states and inputs over every configuration branch, whole RK4 steps,
and which implementation the closed loop uses."""
import math

import numpy as np
import pytest

from awoisv_ros.closed_loop import runner
from awoisv_ros.frenet import load_scenario
from awoisv_ros.sim import PlantConfig, TruthPlant
from awoisv_ros.sim.plant import DEFAULT_RHS, RHS_IMPLEMENTATIONS
from awoisv_ros.vehicle import VehicleParams

VEHICLE = VehicleParams.default()
TWO_AXLE = VehicleParams.from_dict({**{f: getattr(VEHICLE, f) for f in VEHICLE.__dataclass_fields__},
                                    "axle_x": (1.8, -1.6), "mass": 4000.0, "yaw_inertia": 6000.0})
BASE = PlantConfig.default()
CONFIGS = {
    "default": BASE,
    "fiala": BASE.with_changes(tire_model="fiala"),
    "fiala_pure_slip": BASE.with_changes(tire_model="fiala", combined_slip=False),
    "pure_slip": BASE.with_changes(combined_slip=False),
    "no_load_transfer": BASE.with_changes(load_transfer=False),
    "ideal_steering": BASE.with_changes(steering_actuators=False),
    "curvatures": BASE.with_changes(mf_lateral_curvature=0.0, mf_longitudinal_curvature=-0.5),
    "no_damping": BASE.with_changes(low_speed_damping_lon=0.0, low_speed_damping_lat=0.0,
                                    mf_mu_load_sensitivity=0.0),
}
TOLERANCE = 1e-9  # per component: |fast - reference| <= 1e-9 max(1, |reference|)


def assert_agree(fast, reference):
    fast, reference = np.asarray(fast), np.asarray(reference)
    scale = np.maximum(1.0, np.abs(reference))
    worst = np.max(np.abs(fast - reference) / scale)
    assert np.all(np.isfinite(fast)) and worst <= TOLERANCE, f"largest scaled difference {worst:.3g}"


def random_states(plant, rng, count):
    """States covering every regime: any heading, forward/backward/sideways motion, the low-speed
    hand-over (|v| < 1 m/s), standstill, wheel angles over the whole +-steer_max range (+-90 deg
    included), wheel spin and lock (omega far from rolling), large transient slips and lagged
    accelerations up to wheel lift."""
    n, size, tv = plant._n, plant._size, plant.true_vehicle
    states = np.empty((count, size))
    for k in range(count):
        regime = k % 4
        speed = {0: rng.uniform(-15.0, 15.0), 1: rng.uniform(-1.2, 1.2), 2: rng.uniform(-0.05, 0.05),
                 3: rng.uniform(-8.0, 8.0)}[regime]
        beta = rng.uniform(-math.pi, math.pi)
        s = np.empty(size)
        s[:3] = rng.uniform(-500.0, 500.0), rng.uniform(-500.0, 500.0), rng.uniform(-20.0, 20.0)
        s[3], s[4], s[5] = speed * math.cos(beta), speed * math.sin(beta), rng.uniform(-1.5, 1.5)
        delta = rng.uniform(-tv.steer_max, tv.steer_max, n)
        if regime == 3:
            delta[rng.integers(0, n)] = rng.choice([-tv.steer_max, tv.steer_max])  # at the stop
        rolling = (s[3] - s[5] * plant._py) * np.cos(delta) + (s[4] + s[5] * plant._px) * np.sin(delta)
        spin = rng.choice([0.0, 1.0, 30.0], n)  # rolling, slipping, spinning/locked wheels
        s[plant._omega] = rolling / tv.wheel_radius + spin * rng.normal(0.0, 1.0, n)
        s[plant._delta] = delta
        s[plant._kappa] = rng.normal(0.0, 0.3, n) * rng.choice([0.1, 1.0, 5.0])
        s[plant._tan_alpha] = rng.normal(0.0, 0.5, n) * rng.choice([0.1, 1.0, 6.0])
        s[-2], s[-1] = rng.normal(0.0, 4.0, 2) * rng.choice([0.1, 1.0, 6.0])  # up to wheel lift
        states[k] = s
    return states


def random_inputs(plant, rng):
    tv = plant.true_vehicle
    cmd = rng.uniform(-tv.steer_max, tv.steer_max, plant._n)
    torque = rng.uniform(-tv.max_wheel_torque, tv.max_wheel_torque, plant._n) * rng.choice([0.0, 0.1, 1.0])
    return cmd, torque


@pytest.mark.parametrize("vehicle", [VEHICLE, TWO_AXLE], ids=["4-axle", "2-axle"])
@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_compiled_rhs_matches_reference(name, vehicle):
    plant = TruthPlant(vehicle, CONFIGS[name], rhs="numba")
    rng = np.random.default_rng(abs(hash((name, vehicle.n_wheels))) % 2**32)
    lifted = 0
    for s in random_states(plant, rng, 400):
        cmd, torque = random_inputs(plant, rng)
        reference = plant._rhs(s, cmd, torque)
        assert_agree(plant._rhs_compiled(s, cmd, torque), reference)
        lifted += bool(plant._loads(s[-2], s[-1]).min() == 0.0)
    if CONFIGS[name].load_transfer:
        assert lifted > 0  # the wheel-lift branch was exercised


@pytest.mark.parametrize("name", ["default", "fiala", "ideal_steering", "no_load_transfer"])
def test_compiled_steps_match_reference(name):
    """Whole control steps (10 RK4 substeps with the wheel-angle clip) from random states."""
    fast = TruthPlant(VEHICLE, CONFIGS[name], rhs="numba")
    reference = TruthPlant(VEHICLE, CONFIGS[name], rhs="python")
    rng = np.random.default_rng(7)
    states = random_states(fast, rng, 60)
    for s in states:
        cmd, torque = random_inputs(fast, rng)
        fast._s, reference._s = s.copy(), s.copy()
        try:
            expected = reference.step(cmd, torque, 0.02).as_array()
        except FloatingPointError:  # a random state the reference cannot integrate either
            with pytest.raises(FloatingPointError):
                fast.step(cmd, torque, 0.02)
            continue
        assert_agree(fast.step(cmd, torque, 0.02).as_array(), expected)
        assert_agree(fast._s, reference._s)


def test_compiled_plant_tracks_reference_over_a_manoeuvre():
    """5 s from standstill through the low-speed hand-over into a turn with steering at +-90 deg."""
    fast, reference = (TruthPlant(VEHICLE, BASE, rhs=rhs) for rhs in ("numba", "python"))
    for plant in (fast, reference):
        plant.reset(vx=0.0)
    n = VEHICLE.n_wheels
    for k in range(250):
        t = 0.02 * k
        cmd = np.full(n, 0.4 * math.sin(t)) if t < 3.0 else np.full(n, math.pi / 2)
        torque = np.full(n, 300.0 if t < 3.0 else -100.0)
        assert_agree(fast.step(cmd, torque, 0.02).as_array(), reference.step(cmd, torque, 0.02).as_array())


def test_default_is_compiled_and_reference_selectable():
    assert DEFAULT_RHS == "numba" and set(RHS_IMPLEMENTATIONS) == {"numba", "python"}
    assert TruthPlant(VEHICLE).rhs == "numba"
    with pytest.raises(ValueError, match="rhs"):
        TruthPlant(VEHICLE, rhs="fortran")
    built = []
    original = runner.TruthPlant

    def spy(*args, **kwargs):
        built.append(original(*args, **kwargs))
        return built[-1]

    scenario = load_scenario("case3")
    quiet = BASE.with_changes(measurement_noise=False)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner, "TruthPlant", spy)
        fast = runner.simulate(scenario, "ltvmpc", plant_config=quiet, duration=1.0, progress=False)
        slow = runner.simulate(scenario, "ltvmpc", plant_config=quiet, duration=1.0, progress=False,
                               plant_rhs="python")
    assert [p.rhs for p in built] == ["numba", "python"]
    for key in ("x", "y", "psi", "v", "d"):
        np.testing.assert_allclose(fast.series[key], slow.series[key], rtol=1e-9, atol=1e-9)
