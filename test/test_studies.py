"""Model-study CLI (--quick): output files, columns, finite values, and the steering character."""
import csv
import json
import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from awoisv_ros.dynamics import vbr_rhs
from awoisv_ros.kinematics import wheel_angles
from awoisv_ros.studies import cli
from awoisv_ros.studies.character import (
    NEUTRAL,
    NEUTRAL_SLOPE,
    OVERSTEER,
    UNDERSTEER,
    character,
    line_slope,
    local_slopes,
    paper_rule,
)
from awoisv_ros.studies.report import CASE_COLUMNS, FIGURE_EIGHT_COLUMNS, LINE_COLUMNS
from awoisv_ros.vehicle import VehicleParams

FILES = ["figure_eight.csv", "figure_eight.png", "figure_eight_mirrored.csv",
         "figure_eight_mirrored.png", "steady_state.csv", "steering_character.csv",
         "steady_state_LoSM.png", "steady_state_LaSM.png", "summary.md", "summary.json"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("model_study")
    assert cli.main(["--out", str(out), "--quick"]) == 0
    return out


def _rows(path):
    with open(path, newline="") as handle:
        reader = csv.DictReader(handle)
        return reader.fieldnames, list(reader)


def test_all_files_written(study):
    for name in FILES:
        assert (study / name).stat().st_size > 0, name
    assert (study / "figure_eight.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_csv_columns_and_finite_values(study):
    columns, rows = _rows(study / "steady_state.csv")
    assert columns == CASE_COLUMNS
    assert len(rows) == 2 * 2 * 2 * 2  # sweeps x models x beta_R x speeds
    for row in rows:
        for key in ("speed_m_s", "R_m", "beta_deg", "r_rad_s", "slope_rel_per_m_s", "settle_time_s"):
            assert math.isfinite(float(row[key])), (key, row)
        assert row["converged"] == "True"
    columns, lines = _rows(study / "steering_character.csv")
    assert columns == LINE_COLUMNS and len(lines) == 8
    data = np.loadtxt(study / "figure_eight.csv", delimiter=",", skiprows=1)
    with open(study / "figure_eight.csv") as handle:
        assert handle.readline().strip().split(",") == FIGURE_EIGHT_COLUMNS
    assert data.shape[1] == len(FIGURE_EIGHT_COLUMNS) and data.shape[0] > 100
    assert np.all(np.isfinite(data))
    mirrored = np.loadtxt(study / "figure_eight_mirrored.csv", delimiter=",", skiprows=1)
    first = data[:, 1] > 0  # theta_R > 0: the first circle has identical inputs in both variants
    np.testing.assert_allclose(mirrored[first], data[first])
    assert np.all(mirrored[~first, 2] < 0) and np.all(data[~first, 2] > 0)


def test_classification_matches_physics(study):
    _, lines = _rows(study / "steering_character.csv")
    expected = {("LoSM", "30"): UNDERSTEER, ("LoSM", "-30"): OVERSTEER,
                ("LaSM", "85"): UNDERSTEER, ("LaSM", "-85"): OVERSTEER}
    for row in lines:
        assert row["character"] == expected[(row["sweep"], row["beta_R_deg"])], row
        assert row["agrees"] == "True"
        r_low, r_high = float(row["R_min_speed_m"]), float(row["R_max_speed_m"])
        assert (r_high > r_low) == (row["character"] == UNDERSTEER)
    summary = json.loads((study / "summary.json").read_text())
    for sweep in ("LoSM", "LaSM"):
        for model in ("vbr", "plant"):
            assert summary["rule"][sweep][model]["rule_holds"] is True
    assert "Does the paper's sign rule hold?" in (study / "summary.md").read_text()


def test_model_steady_states_are_equilibria(study):
    """The vbr rows agree with an independent root solve of dbeta/dt = dr/dt = 0."""
    vehicle = VehicleParams.default()
    _, rows = _rows(study / "steady_state.csv")
    for row in (r for r in rows if r["model"] == "vbr"):
        theta, beta_R, v = (math.radians(float(row["theta_R_deg"])), math.radians(float(row["beta_R_deg"])),
                            float(row["v_target_m_s"]))
        delta = wheel_angles(theta, beta_R, vehicle.wheel_positions)
        beta, r = fsolve(lambda z: vbr_rhs([v, z[0], z[1]], delta, vehicle)[1:],
                         [beta_R, v * math.tan(theta)], xtol=1e-12)
        assert float(row["R_m"]) == pytest.approx(v / r, rel=1e-5)
        assert math.radians(float(row["beta_deg"])) == pytest.approx(beta, abs=1e-6)


def test_bad_config_is_a_usage_error(tmp_path):
    bad = tmp_path / "plant.yaml"
    bad.write_text("plant:\n  dt: 0.01\n")
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["--out", str(tmp_path / "out"), "--quick", "--plant-config", str(bad)])
    assert exit_info.value.code == 2
    assert not (tmp_path / "out").exists()


def test_character_helpers():
    assert character(0.5 * NEUTRAL_SLOPE) == NEUTRAL
    assert character(-0.5 * NEUTRAL_SLOPE) == NEUTRAL
    assert character(2 * NEUTRAL_SLOPE) == UNDERSTEER
    assert character(-2 * NEUTRAL_SLOPE) == OVERSTEER
    with pytest.raises(ValueError):
        character(math.nan)
    theta = math.atan(1 / 15)
    assert paper_rule(theta, 0.0) == NEUTRAL
    assert paper_rule(theta, 0.5) == UNDERSTEER and paper_rule(-theta, -0.5) == UNDERSTEER
    assert paper_rule(theta, -0.5) == OVERSTEER and paper_rule(-theta, math.pi / 2) == OVERSTEER
    speeds, radii = [1.0, 2.0, 3.0], [15.0, 15.3, 15.9]
    np.testing.assert_allclose(local_slopes(speeds, radii, 15.0), [0.02, 0.03, 0.04])
    assert line_slope(speeds, radii, 15.0) == pytest.approx(0.03)
    with pytest.raises(ValueError):
        line_slope([1.0], [15.0], 15.0)
