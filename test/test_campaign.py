"""awoisv-campaign: spec parsing, perturbations, statistics, and a tiny campaign on a dask
LocalCluster (2 short runs) that is interrupted after its first stored run and then resumed."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from awoisv_ros.closed_loop import campaign as cp
from awoisv_ros.sim import PlantConfig
from awoisv_ros.vehicle import VehicleParams

TINY = """
campaign:
  name: tiny
  baseline: ltvmpc
  controllers: [ltvmpc, ft-ltvmpc]
  scenarios:
    c3: {scenario: case3}
  seeds: [3]
  duration: 2.0
  perturbations:
    soft: {cornering_stiffness: 0.8, transport_delay_steps: 1}
"""


@pytest.fixture
def tiny_spec(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


def test_default_spec_covers_cases_1_to_3_with_ten_seeds_and_perturbations():
    camp = cp.load_campaign(cp.config_file(cp.DEFAULT_SPEC))
    assert {s["scenario"] for s in camp.scenarios.values()} == {"case1", "case2", "case3"}
    assert camp.seeds == tuple(range(10))
    assert "nominal" in camp.perturbations and len(camp.perturbations) >= 5
    assert camp.baseline == "ltvmpc"
    quick = cp.load_campaign(cp.config_file(cp.DEFAULT_SPEC), quick=True)
    assert len(quick.runs()) < len(camp.runs())


@pytest.mark.parametrize("text, message", [
    ("campaign: {controllers: [foo], scenarios: [case3]}", "unknown controller"),
    ("campaign: {controllers: [ltvmpc], scenarios: [case3], perturbations: {p: {massy: 2}}}", "unknown key"),
    ("campaign: {controllers: [ltvmpc], scenarios: [case3], perturbations: {p: {mass: -1}}}", "> 0"),
    ("campaign: {controllers: [ltvmpc], scenarios: [case3], seeds: [-1]}", "seeds"),
    ("campaign: {controllers: [ltvmpc], scenarios: [case3], baseline: nmpc}", "baseline"),
    ("campaign: {controllers: {x: {controller: ltvmpc, mpc: {horizon: 1}}}, scenarios: [case3]}", "horizon"),
    ("campaign: {controllers: [ltvmpc], scenarios: [nowhere]}", "scenarios.nowhere"),
    # a parameter next to `controller` instead of under `mpc` was silently ignored: the run used
    # the defaults under the variant's label
    ("campaign: {controllers: {x: {controller: ltvmpc, osqp_scaling: 0}}, scenarios: [case3]}",
     r"controllers\.x: unknown key\(s\) osqp_scaling"),
    ("campaign: {controllers: [ltvmpc], scenarios: {c: {scenario: case3, sped: 2}}}", r"scenarios\.c: unknown key"),
])
def test_bad_specs_are_refused_with_a_clear_error(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        cp.load_campaign(path)


def test_perturbations_scale_the_plant_file_and_set_the_actuators():
    vehicle, plant = VehicleParams.default(), PlantConfig.default()
    pv, pc, delay = cp.perturbed_plant(vehicle, plant, {
        "mass": 1.2, "cornering_stiffness": 0.7, "steer_time_constant": 0.15, "steer_rate_max": 45.0,
        "transport_delay_steps": 2, "noise_scale": 2.0})
    assert pc.mass_scale == pytest.approx(plant.mass_scale * 1.2)
    assert pc.cornering_stiffness_scale == pytest.approx(plant.cornering_stiffness_scale * 0.7)
    assert pc.yaw_inertia_scale == plant.yaw_inertia_scale
    assert pc.noise_position == pytest.approx(2 * plant.noise_position)
    assert pv.steer_time_constant == pytest.approx(0.15)
    assert pv.steer_rate_max == pytest.approx(math.radians(45.0))
    assert pv.mass == vehicle.mass   # the plant scales mass through its config
    assert delay == 2


def test_paired_wins_use_the_tolerance():
    assert cp.paired_wins([1.0, 2.0, 3.0], [2.0, 2.0, 2.0]).tolist() == [1, 0, 0]
    assert cp.paired_wins([1.0, 2.2, 2.3], [2.0, 2.0, 2.0], tolerance=0.1).tolist() == [1, 1, 0]


def test_bootstrap_interval_of_a_win_rate():
    wins = np.array([1] * 16 + [0] * 4, dtype=float)
    lo, hi = cp.bootstrap_interval(wins)
    assert lo < 0.8 < hi and 0.0 <= lo and hi <= 1.0
    # the percentile interval of a mean of n Bernoulli(0.8) samples is about +-1.96 sqrt(p(1-p)/n)
    assert hi - lo == pytest.approx(2 * 1.96 * math.sqrt(0.8 * 0.2 / 20), rel=0.25)
    assert cp.bootstrap_interval(np.ones(5)) == (1.0, 1.0)
    assert all(math.isnan(x) for x in cp.bootstrap_interval([1.0]))


def test_compare_reports_the_win_rate_and_median_change():
    pairs = [(0.9, 1.0), (0.8, 1.0), (1.2, 1.0), (0.5, 1.0)]
    c = cp.compare(pairs, 0.0)
    assert c["n"] == 4 and c["win_rate"] == 0.75
    assert c["median_change_pct"] == pytest.approx(-15.0)
    assert c["win_ci"][0] <= 0.75 <= c["win_ci"][1]
    assert cp.compare([(None, 1.0)], 0.0)["n"] == 0


def test_tiny_campaign_on_dask_is_stored_run_by_run_and_resumes_after_an_interruption(tiny_spec, tmp_path,
                                                                                       monkeypatch):
    camp = cp.load_campaign(tiny_spec)
    assert len(camp.runs()) == 2
    out = tmp_path / "out"
    real_store = cp.store

    def store_then_interrupt(record, runs_dir):
        real_store(record, runs_dir)
        raise KeyboardInterrupt  # as Ctrl-C right after the first finished run was stored

    monkeypatch.setattr(cp, "store", store_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        cp.run_campaign(camp, out, workers=1, progress=False)
    stored = sorted((out / "runs").glob("*.json"))
    assert len(stored) == 1 and not list((out / "runs").glob("*.tmp"))
    first = json.loads(stored[0].read_text())
    assert first["status"] == "ok" and first["seed"] == 3
    assert first["run"]["perturbation_values"] == {"cornering_stiffness": 0.8, "transport_delay_steps": 1}
    assert first["metrics"]["duration_s"] > 1.5

    monkeypatch.setattr(cp, "store", real_store)
    summary, executed = cp.run_campaign(camp, out, workers=1, progress=False)
    assert executed == 1                                     # only the missing run
    assert json.loads(stored[0].read_text()) == first        # the stored one was kept as it was
    assert summary["ok"] == 2 and not summary["failed"]
    comp = summary["comparisons"]["ft-ltvmpc"]["lateral_error_median_m"]["all"]
    assert comp["n"] == 1 and comp["win_rate"] in (0.0, 1.0)
    for name in ("summary.md", "summary.json", "box_lateral_error_median_m.png"):
        assert (out / name).stat().st_size > 0
    assert "ft-ltvmpc" in (out / "summary.md").read_text()

    _, executed = cp.run_campaign(camp, out, workers=1, progress=False)
    assert executed == 0                                     # everything resumed from disk


def test_a_changed_run_spec_is_not_taken_from_disk(tiny_spec, tmp_path):
    camp = cp.load_campaign(tiny_spec)
    runs = camp.runs()
    record = {"run": runs[0], "seed": 3, "status": "ok", "reason": "", "metrics": {}}
    cp.store(record, tmp_path)
    assert set(cp.load_finished(tmp_path, runs)) == {runs[0]["key"]}
    changed = dict(runs[0], duration=5.0)
    assert cp.load_finished(tmp_path, [changed]) == {}
    (tmp_path / f"{runs[1]['key']}.json").write_text("{truncated")
    assert runs[1]["key"] not in cp.load_finished(tmp_path, runs)


SHIPPED_SPECS = sorted((Path(__file__).resolve().parents[1] / "docs" / "campaigns").glob("*.yaml"))


@pytest.mark.parametrize("spec", SHIPPED_SPECS, ids=lambda p: p.stem)
def test_every_shipped_campaign_spec_loads_and_its_overrides_apply(spec, monkeypatch):
    """The documented campaigns (docs/campaigns) still parse, every scenario loads and every
    controller's mpc overrides give a valid configuration, run from the repository root as their
    headers say."""
    monkeypatch.chdir(spec.parents[2])
    camp = cp.load_campaign(spec)
    cp._check_buildable(camp)
    assert camp.runs()
