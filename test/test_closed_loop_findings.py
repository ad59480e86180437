"""The paper's qualitative findings in closed loop against the truth plant (mismatched parameters,
magic-formula tires, load transfer, steering actuators, Table 3 measurement noise), reduced size:
the first 22 s of Case 2 at 5 m/s (lead-in, heading ramp to 30 deg, first curvature wave) and the
first 40 s of Case 3."""
import pytest

from awoisv_ros.closed_loop.runner import simulate
from awoisv_ros.frenet import load_scenario

DURATION = 22.0  # s, Case 2
CASE3_DURATION = 40.0  # s


@pytest.fixture(scope="module")
def runs():
    scenario = load_scenario("case2")
    return {name: simulate(scenario, name, duration=DURATION, progress=False).metrics
            for name in ("cmpc", "ltvmpc", "t-ltvmpc", "ft-ltvmpc")}


def test_cmpc_cannot_track_the_heading_reference(runs):
    # the reference relative heading reaches 30 deg; C-MPC keeps the body on the path tangent
    assert runs["cmpc"]["heading_error_max_deg"] > 15.0
    assert runs["cmpc"]["heading_error_median_deg"] > 3 * runs["ltvmpc"]["heading_error_median_deg"]


@pytest.mark.parametrize("name", ["ltvmpc", "t-ltvmpc", "ft-ltvmpc"])
def test_vbr_controllers_track_lateral_position_and_heading_together(runs, name):
    m = runs[name]
    assert m["lateral_error_max_m"] < 0.15      # paper Case 1 @ 8 m/s: 0.15 m
    assert m["heading_error_max_deg"] < 5.0     # paper: 7 deg
    assert m["solver_failures"] == 0


def test_filtered_tube_is_smoother_than_raw_tube(runs):
    assert runs["ft-ltvmpc"]["input_smoothness_sigma_avg"] < runs["t-ltvmpc"]["input_smoothness_sigma_avg"]


@pytest.fixture(scope="module")
def case3_runs():
    """The first 40 s of Case 3 (start from standstill, LoSDM and the first DSDM segment)."""
    scenario = load_scenario("case3")
    return {name: simulate(scenario, name, duration=CASE3_DURATION, progress=False).metrics
            for name in ("ltvmpc", "t-ltvmpc", "ft-ltvmpc")}


@pytest.mark.parametrize("name", ["t-ltvmpc", "ft-ltvmpc"])
def test_tube_variants_beat_ltvmpc_on_median_errors_in_case3(case3_runs, name):
    tube, base = case3_runs[name], case3_runs["ltvmpc"]
    assert tube["lateral_error_median_m"] < base["lateral_error_median_m"]
    assert tube["heading_error_median_deg"] < base["heading_error_median_deg"]


def test_filtered_tube_is_smoother_than_raw_tube_and_ltvmpc_in_case3(case3_runs):
    assert case3_runs["ft-ltvmpc"]["input_smoothness_sigma_avg"] < case3_runs["t-ltvmpc"]["input_smoothness_sigma_avg"]
    assert case3_runs["ft-ltvmpc"]["input_smoothness_sigma_avg"] < case3_runs["ltvmpc"]["input_smoothness_sigma_avg"]
