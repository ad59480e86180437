"""Truth plant: configuration, determinism, actuators, energy, loads, tires, low speed, errors."""
import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from awoisv_ros.dynamics import vbr_rhs
from awoisv_ros.kinematics import wheel_angles
from awoisv_ros.sim import PlantConfig, SpeedController, TruthPlant, default_plant_file
from awoisv_ros.sim.magic_formula import MagicFormulaTire
from awoisv_ros.vehicle import GRAVITY, VehicleParams

VEHICLE = VehicleParams.default()
N = VEHICLE.n_wheels
QUIET = PlantConfig.default().with_changes(measurement_noise=False)
LOSM_THETA = math.atan(1.0 / 15.0)


def kinetic_energy(plant, state):
    tv = plant.true_vehicle
    return (0.5 * tv.mass * (state.vx**2 + state.vy**2) + 0.5 * tv.yaw_inertia * state.r**2
            + 0.5 * tv.wheel_inertia * float(np.sum(np.square(state.omega))))


def turn_reset(plant, v, theta_R, beta_R):
    delta = wheel_angles(theta_R, beta_R, VEHICLE.wheel_positions)
    plant.reset(vx=v * math.cos(beta_R), vy=v * math.sin(beta_R), r=v * math.tan(theta_R), delta=delta)
    return delta


def drive(plant, controller, v_ref, delta, seconds, beta_ref=None, dt=0.02):
    states = []
    for _ in range(int(round(seconds / dt))):
        torque = controller.torques(v_ref, 0.0, plant.measure(), dt, beta_ref=beta_ref)
        states.append(plant.step(delta, torque, dt))
    return states


# ---------------------------------------------------------------- configuration
def test_yaml_matches_defaults_and_validation():
    assert PlantConfig.from_yaml(default_plant_file()) == PlantConfig.default()
    assert PlantConfig.default().dt <= 0.002
    with pytest.raises(ValueError, match="dt"):
        PlantConfig(dt=0.005)
    with pytest.raises(ValueError, match="tire_model"):
        PlantConfig(tire_model="brush")
    with pytest.raises(ValueError, match="unknown plant parameter"):
        PlantConfig.from_dict({"mass_scal": 1.0})
    with pytest.raises(ValueError, match="load_transfer"):
        PlantConfig(load_transfer="yes")
    with pytest.raises(ValueError, match="mass_scale"):
        PlantConfig(mass_scale=-1.0)
    assert PlantConfig.from_dict({"tire_model": "fiala"}).tire_model == "fiala"


def test_parameter_errors_are_applied():
    plant = TruthPlant(VEHICLE, QUIET)
    tv = plant.true_vehicle
    assert tv.mass == pytest.approx(VEHICLE.mass * QUIET.mass_scale)
    assert tv.yaw_inertia == pytest.approx(VEHICLE.yaw_inertia * QUIET.yaw_inertia_scale)
    assert tv.cornering_stiffness == pytest.approx(
        VEHICLE.cornering_stiffness * QUIET.cornering_stiffness_scale)
    assert tv.friction_coefficient == pytest.approx(VEHICLE.friction_coefficient * QUIET.friction_scale)
    assert plant.vehicle is VEHICLE


# ---------------------------------------------------------------- determinism and noise
def _noisy_run(seed):
    plant = TruthPlant(VEHICLE, PlantConfig.default().with_changes(seed=seed))
    controller = SpeedController(VEHICLE)
    delta = turn_reset(plant, 3.0, LOSM_THETA, math.radians(20.0))
    measured, true = [], []
    for _ in range(25):
        m = plant.measure()
        measured.append([m.x, m.y, m.psi, m.vx, m.vy, m.r, *m.delta, *m.omega])
        true.append(plant.step(delta, controller.torques(3.0, 0.0, m, 0.02), 0.02))
    return np.array(measured), np.array([[s.x, s.y, s.psi, s.vx, s.vy, s.r, *s.omega] for s in true])


def test_same_seed_identical_different_seed_different_noise():
    m1, s1 = _noisy_run(7)
    m2, s2 = _noisy_run(7)
    m3, _ = _noisy_run(8)
    np.testing.assert_array_equal(m1, m2)
    np.testing.assert_array_equal(s1, s2)
    assert np.all(np.isfinite(m1)) and np.all(np.isfinite(s1))
    assert np.abs(m1 - m3).max() > 1e-3


def test_measurement_noise_magnitudes_and_off_switch():
    plant = TruthPlant(VEHICLE, PlantConfig.default())
    plant.reset(vx=4.0)
    samples = np.array([[m.x, m.y, m.psi, m.r, m.beta, m.v, m.delta[0]]
                        for m in (plant.measure() for _ in range(4000))])
    cfg = plant.config
    expected = [cfg.noise_position, cfg.noise_position, cfg.noise_heading, cfg.noise_yaw_rate,
                cfg.noise_sideslip, cfg.noise_speed, cfg.noise_wheel_angle]
    np.testing.assert_allclose(samples.std(axis=0), expected, rtol=0.06)
    np.testing.assert_allclose(samples.mean(axis=0), [0, 0, 0, 0, 0, 4.0, 0], atol=0.01)
    quiet = TruthPlant(VEHICLE, QUIET)
    quiet.reset(vx=4.0)
    np.testing.assert_array_equal(quiet.measure().as_array(), quiet.state.as_array())


# ---------------------------------------------------------------- straight driving and energy
def test_straight_driving_keeps_lane_and_heading():
    plant = TruthPlant(VEHICLE, QUIET)
    plant.reset(vx=5.0)
    states = drive(plant, SpeedController(VEHICLE), 5.0, np.zeros(N), 3.0)
    end = states[-1]
    assert abs(end.y) < 1e-9 and abs(end.psi) < 1e-9 and abs(end.vy) < 1e-9
    assert end.x == pytest.approx(15.0, rel=0.01)
    assert end.v == pytest.approx(5.0, abs=0.02)


@pytest.mark.parametrize("beta_deg", [0.0, 30.0])
def test_coasting_loses_energy_monotonically(beta_deg):
    plant = TruthPlant(VEHICLE, QUIET)
    delta = (np.zeros(N) if beta_deg == 0.0
             else turn_reset(plant, 5.0, LOSM_THETA, math.radians(beta_deg)))
    if beta_deg == 0.0:
        plant.reset(vx=5.0)
    energy = [kinetic_energy(plant, plant.state)]
    for _ in range(60):
        energy.append(kinetic_energy(plant, plant.step(delta, np.zeros(N), 0.05)))
    steps = np.diff(energy)
    assert np.all(steps < 0.0)
    assert energy[-1] < 0.97 * energy[0]


# ---------------------------------------------------------------- steering actuators
def test_steering_rate_limit_then_first_order_lag():
    plant = TruthPlant(VEHICLE, QUIET)
    plant.reset()
    tau, rate_max = VEHICLE.steer_time_constant, VEHICLE.steer_rate_max
    target = 0.5
    dt = 0.005
    angles, rates = [], []
    for _ in range(100):
        s = plant.step(np.full(N, target), np.zeros(N), dt)
        angles.append(s.delta[0])
        rates.append(s.delta_rate[0])
    angles = np.array(angles)
    t = dt * np.arange(1, 101)
    assert np.max(np.diff(angles)) / dt <= rate_max * (1 + 1e-9)
    assert np.max(rates) <= rate_max + 1e-12
    knee = (target - tau * rate_max) / rate_max  # end of the rate-limited phase
    early = t < knee - 1e-9
    np.testing.assert_allclose(angles[early], rate_max * t[early], rtol=1e-6)
    late = t > knee + 0.02
    expected = target - tau * rate_max * np.exp(-(t[late] - knee) / tau)
    np.testing.assert_allclose(angles[late], expected, atol=2e-4)


def test_small_steering_step_is_first_order():
    plant = TruthPlant(VEHICLE, QUIET)
    plant.reset()
    tau = VEHICLE.steer_time_constant
    s = plant.step(np.full(N, 0.02), np.zeros(N), tau)
    assert s.delta[0] == pytest.approx(0.02 * (1.0 - math.exp(-1.0)), rel=1e-4)


def test_steering_angle_limit():
    small = VEHICLE.scaled(steer_max=0.5)
    plant = TruthPlant(small, QUIET)
    plant.reset()
    for _ in range(80):
        s = plant.step(np.full(N, 3.0), np.zeros(N), 0.02)
        assert np.all(np.abs(s.delta) <= small.steer_max + 1e-12)
    np.testing.assert_allclose(s.delta, small.steer_max, atol=1e-7)
    plant = TruthPlant(VEHICLE, QUIET)
    plant.reset()
    s = plant.step(np.full(N, -10.0), np.zeros(N), 2.0)
    np.testing.assert_allclose(s.delta, -math.pi / 2, atol=1e-6)


def test_ideal_actuators_switch():
    plant = TruthPlant(VEHICLE, QUIET.with_changes(steering_actuators=False))
    plant.reset()
    s = plant.step(np.full(N, 0.4), np.zeros(N), 0.01)
    np.testing.assert_allclose(s.delta, 0.4)


# ---------------------------------------------------------------- turning and loads
def test_low_speed_turn_matches_kinematic_yaw_rate():
    plant = TruthPlant(VEHICLE, QUIET)
    delta = turn_reset(plant, 1.0, LOSM_THETA, 0.0)
    end = drive(plant, SpeedController(VEHICLE), 1.0, delta, 3.0)[-1]
    assert end.r == pytest.approx(end.speed / 15.0, rel=0.005)


def test_load_transfer_turn_and_acceleration():
    plant = TruthPlant(VEHICLE, QUIET)
    delta = turn_reset(plant, 5.0, LOSM_THETA, 0.0)
    weight = plant.wheel_load_sum
    assert weight == pytest.approx(plant.true_vehicle.mass * GRAVITY)
    controller = SpeedController(VEHICLE)
    for _ in range(50):
        plant.step(delta, controller.torques(5.0, 0.0, plant.state, 0.02), 0.02)
        fz = plant.tire_forces().fz
        assert fz.sum() == pytest.approx(weight, rel=1e-12)
    fz = plant.tire_forces().fz
    assert np.all(fz[1::2] > fz[0::2])  # left turn: right (outer) wheels carry more
    shift = 0.5 * (fz[1::2] - fz[0::2]).sum()
    tv = plant.true_vehicle
    a_y = plant.state.speed * plant.state.r
    assert shift == pytest.approx(tv.mass * a_y * tv.cg_height / tv.track, rel=0.03)

    plant.reset(vx=2.0)
    static = plant.true_vehicle.static_wheel_loads
    for _ in range(25):
        plant.step(np.zeros(N), np.full(N, 2000.0), 0.02)
    fz = plant.tire_forces().fz
    assert fz.sum() == pytest.approx(weight, rel=1e-12)
    assert np.all(fz[:2] < static[:2]) and np.all(fz[-2:] > static[-2:])  # front unloads
    axle = fz[0::2] + fz[1::2]
    assert np.all(np.diff(axle) > 0.0)  # affine in x: rises monotonically front -> rear

    off = TruthPlant(VEHICLE, QUIET.with_changes(load_transfer=False))
    off.reset(vx=2.0)
    off.step(np.zeros(N), np.full(N, 2000.0), 0.5)
    np.testing.assert_array_equal(off.tire_forces().fz, static)


# ---------------------------------------------------------------- tires
def _tire():
    c = PlantConfig.default()
    return MagicFormulaTire(36000.0, 0.8, 12262.5, lateral_shape=c.mf_lateral_shape,
                            lateral_curvature=c.mf_lateral_curvature,
                            stiffness_peak_load=c.mf_stiffness_peak_load,
                            mu_load_sensitivity=c.mf_mu_load_sensitivity,
                            longitudinal_stiffness=c.mf_longitudinal_stiffness,
                            longitudinal_shape=c.mf_longitudinal_shape,
                            longitudinal_curvature=c.mf_longitudinal_curvature,
                            combined_lateral=c.mf_combined_lateral,
                            combined_longitudinal=c.mf_combined_longitudinal)


def test_magic_formula_stiffness_friction_and_signs():
    tire = _tire()
    fz0 = tire.fz_nominal
    assert float(tire.cornering_stiffness(fz0)) == pytest.approx(36000.0)
    k = tire.cornering_stiffness(np.array([0.5, 1.0, 1.5]) * fz0)
    assert np.all(np.diff(k) > 0) and np.all(np.diff(k / (np.array([0.5, 1.0, 1.5]) * fz0)) < 0)
    h = 1e-6
    fy = tire.forces(np.zeros(2), np.array([-h, h]), np.full(2, fz0), combined=False)[1]
    assert (fy[1] - fy[0]) / (2 * h) == pytest.approx(-36000.0, rel=1e-4)
    fx, fy, mu = tire.forces(np.array([0.1, -0.1]), np.array([0.1, -0.1]), np.full(2, fz0))
    assert fx[0] > 0 > fx[1] and fy[0] < 0 < fy[1]
    assert float(mu[0]) == pytest.approx(0.8)
    alphas = np.linspace(0.0, 1.5, 300)
    peak = np.abs(tire.forces(np.zeros(300), alphas, np.full(300, fz0), combined=False)[1]).max()
    assert peak == pytest.approx(0.8 * fz0, rel=1e-3)


def test_combined_slip_reduces_lateral_force():
    tire = _tire()
    fz = np.full(3, tire.fz_nominal)
    alpha = np.full(3, 0.05)
    kappa = np.array([0.0, 0.05, 0.15])
    fy = tire.forces(kappa, alpha, fz, combined=True)[1]
    assert abs(fy[0]) > abs(fy[1]) > abs(fy[2])
    fy_pure = tire.forces(kappa, alpha, fz, combined=False)[1]
    np.testing.assert_allclose(fy_pure, fy_pure[0])
    # in the plant: same turn, strong drive torque -> less lateral force with combined slip on
    totals = {}
    for combined in (True, False):
        plant = TruthPlant(VEHICLE, QUIET.with_changes(combined_slip=combined))
        delta = turn_reset(plant, 4.0, LOSM_THETA, math.radians(30.0))
        plant.step(delta, np.full(N, 4000.0), 0.3)
        forces = plant.tire_forces()
        assert np.all(forces.slip_ratio > 0.02)
        totals[combined] = np.abs(forces.fy).sum() / np.abs(np.tan(forces.slip_angle)).sum()
    assert totals[True] < 0.95 * totals[False]


def test_reduced_plant_reproduces_vbr_model_steady_state():
    """All extra effects off, Fiala tire, no parameter error: the plant's steady turn is the
    controller model's (R differs only by the yaw moment of the drive forces the model omits)."""
    cfg = QUIET.with_changes(steering_actuators=False, load_transfer=False, combined_slip=False,
                             tire_model="fiala", mass_scale=1.0, yaw_inertia_scale=1.0,
                             cornering_stiffness_scale=1.0, friction_scale=1.0,
                             rolling_resistance=0.0)
    v, beta_R = 3.0, math.radians(30.0)
    delta = wheel_angles(LOSM_THETA, beta_R, VEHICLE.wheel_positions)
    beta_m, r_m = fsolve(lambda z: vbr_rhs([v, z[0], z[1]], delta, VEHICLE)[1:], [beta_R, 0.2])
    plant = TruthPlant(VEHICLE, cfg)
    plant.reset(vx=v * math.cos(beta_m), vy=v * math.sin(beta_m), r=r_m, delta=delta)
    end = drive(plant, SpeedController(VEHICLE), v, delta, 4.0, beta_ref=beta_R)[-1]
    assert math.atan2(end.vy, end.vx) == pytest.approx(beta_m, abs=math.radians(0.01))
    assert end.speed / end.r == pytest.approx(v / r_m, rel=2e-3)


# ---------------------------------------------------------------- low speed and errors
def test_standstill_is_stable_without_drift():
    plant = TruthPlant(VEHICLE, PlantConfig.default())  # noise on, controller sees measurements
    delta = wheel_angles(LOSM_THETA, math.radians(40.0), VEHICLE.wheel_positions)
    plant.reset(vx=0.8 * math.cos(0.7), vy=0.8 * math.sin(0.7), delta=delta)
    controller = SpeedController(VEHICLE)
    states = drive(plant, controller, 0.0, delta, 8.0)
    assert controller.holding
    rest = states[150:]  # from 3 s on: stopped, 5 s of hold with noisy measurements
    xy = np.array([[s.x, s.y, s.psi] for s in rest])
    assert np.ptp(xy[:, 0]) < 1e-4 and np.ptp(xy[:, 1]) < 1e-4 and np.ptp(xy[:, 2]) < 2e-5
    assert max(s.speed for s in rest) < 2e-4
    plant = TruthPlant(VEHICLE, QUIET)  # exactly at rest with steered wheels, no torque
    plant.reset(delta=delta)
    end = plant.step(delta, np.zeros(N), 10.0)
    assert abs(end.x) < 1e-9 and abs(end.y) < 1e-9 and end.speed < 1e-9


def test_bad_commands_raise_and_keep_state():
    plant = TruthPlant(VEHICLE, QUIET)
    before = plant.reset(vx=2.0)
    for bad in (np.full(N, np.nan), np.full(N, np.inf), np.zeros(N - 1), np.zeros((2, N)), "abc"):
        with pytest.raises(ValueError):
            plant.step(bad, np.zeros(N), 0.02)
        with pytest.raises(ValueError):
            plant.step(np.zeros(N), bad, 0.02)
    for duration in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="duration"):
            plant.step(np.zeros(N), np.zeros(N), duration)
    with pytest.raises(ValueError, match="vx"):
        plant.reset(vx=np.nan)
    with pytest.raises(ValueError, match="delta"):
        plant.reset(delta=np.zeros(3))
    np.testing.assert_array_equal(plant.state.as_array(), before.as_array())


def test_odd_durations_and_two_axle_vehicle():
    plant = TruthPlant(VEHICLE, QUIET)
    plant.reset(vx=3.0)
    s = plant.step(np.zeros(N), np.zeros(N), 0.0237)
    assert s.t == pytest.approx(0.0237)
    two = VehicleParams.from_dict({**{f: getattr(VEHICLE, f) for f in VEHICLE.__dataclass_fields__},
                                   "axle_x": (1.8, -1.6), "mass": 4000.0, "yaw_inertia": 6000.0})
    plant = TruthPlant(two, QUIET)
    delta = wheel_angles(math.atan(1 / 10), 0.3, two.wheel_positions)
    plant.reset(vx=2.0 * math.cos(0.3), vy=2.0 * math.sin(0.3), r=0.2, delta=delta)
    end = drive(plant, SpeedController(two), 2.0, delta, 2.0, beta_ref=0.3)[-1]
    assert end.speed / end.r == pytest.approx(10.0, rel=0.02)
    assert plant.tire_forces().fz.sum() == pytest.approx(plant.wheel_load_sum)


def test_signed_speed_and_sideslip_convention():
    plant = TruthPlant(VEHICLE, QUIET)
    s = plant.reset(vx=-2.0, vy=-1.0)
    assert s.v == pytest.approx(-math.sqrt(5.0)) and s.beta == pytest.approx(math.atan(0.5))
    s = plant.reset(vx=0.0, vy=1.5)
    assert s.beta == pytest.approx(math.pi / 2) and s.v == pytest.approx(1.5)
    s = plant.reset(vx=0.0, vy=-1.5)
    assert s.beta == pytest.approx(math.pi / 2) and s.v == pytest.approx(-1.5)
