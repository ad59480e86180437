"""The paper's qualitative findings in closed loop against the truth plant (mismatched parameters,
magic-formula tires, load transfer, steering actuators, Table 3 measurement noise), checked over
several noise seeds as win rates, on reduced-size runs (executed by the campaign's dask executor):
the first 22 s of Case 2 at 5 m/s (lead-in,
heading ramp to 30 deg, first curvature wave), the first 40 s of Case 3 (start from standstill,
+20 deg diagonal, first turn) and the first 14 s of Case 1 at 8 m/s against a plant with 30 % softer
tires.

Rule: a ranking claim holds when the controller wins it (paired, same seed) on at least WIN_SHARE
of the seeds; a bound holds when it holds on every seed. A paper claim that does not hold by this
rule is checked as not holding, and docs/results.md says so: the tests fail when the outcome
changes either way, and no outcome rests on one seed. With the paper's tube two claims failed
(Case 3, first 40 s, seeds 0-3: FT-LTVMPC's lateral median -, +7, +67, +84 % against LTVMPC's;
Case 1 at 8 m/s, stiffness x0.7, seeds 0-1: FT's max lateral error 2.2x LTVMPC's); the default
nominal correction (T_c = 0.1 s; chosen on a sweep over seeds 0-3 that includes these runs,
confirmed on seeds 4-7 of Cases 1-3 under four plant perturbations, docs/results.md) turned both,
and the tests now check them as holding.
"""
import numpy as np
import pytest
import yaml

from awoisv_ros.closed_loop.campaign import execute_on_dask, load_campaign

CASE2_DURATION = 22.0  # s
CASE3_DURATION = 40.0  # s
CASE1_DURATION = 14.0  # s
CASE2_SEEDS = (0, 1)
CASE3_SEEDS = (0, 1, 2, 3)
CASE1_SEEDS = (0, 1)
WIN_SHARE = 0.75
SOFT_TIRES = 0.7       # x the plant file's cornering-stiffness scale

STUDIES = {   # label -> (scenario, speed (m/s) or None, controllers, seeds, duration (s), perturbation)
    "case2": ("case2", None, ("cmpc", "ltvmpc", "t-ltvmpc", "ft-ltvmpc"), CASE2_SEEDS, CASE2_DURATION, {}),
    "case3": ("case3", None, ("ltvmpc", "t-ltvmpc", "ft-ltvmpc"), CASE3_SEEDS, CASE3_DURATION, {}),
    "case1_soft": ("case1", 8.0, ("ltvmpc", "ft-ltvmpc"), CASE1_SEEDS, CASE1_DURATION,
                   {"cornering_stiffness": SOFT_TIRES}),
}


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """label -> {seed: {controller: metrics}}: every run of the three studies as one campaign-style
    batch on a local dask cluster of 2 worker processes (the product's campaign executor)."""
    runs = []
    for label, (scenario, speed, controllers, seeds, duration, pert) in STUDIES.items():
        spec = tmp_path_factory.mktemp("spec") / f"{label}.yaml"
        spec.write_text(yaml.safe_dump({"campaign": {
            "name": label, "controllers": list(controllers), "seeds": list(seeds), "duration": duration,
            "scenarios": {label: {"scenario": scenario, "speed": speed}},
            "perturbations": {"p": pert}}}))
        runs += load_campaign(spec).runs()
    out = {label: {} for label in STUDIES}
    for record in execute_on_dask(runs, workers=2):
        assert record["status"] == "ok", record["reason"]
        run = record["run"]
        out[run["scenario_label"]].setdefault(run["seed"], {})[run["controller"]] = record["metrics"]
    return out


def win_rate(runs, name, base, key) -> float:
    """Share of seeds on which `name` has a lower `key` than `base` (paired: same seed)."""
    return float(np.mean([by[name][key] < by[base][key] for by in runs.values()]))


@pytest.fixture(scope="module")
def case2(studies):
    return studies["case2"]


@pytest.fixture(scope="module")
def case3(studies):
    return studies["case3"]


@pytest.fixture(scope="module")
def case1_soft(studies):
    return studies["case1_soft"]


def test_cmpc_cannot_track_the_heading_reference_on_every_seed(case2):
    # the reference relative heading reaches 30 deg; C-MPC keeps the body on the path tangent
    for by in case2.values():
        assert by["cmpc"]["heading_error_max_deg"] > 15.0
        assert by["cmpc"]["heading_error_median_deg"] > 3 * by["ltvmpc"]["heading_error_median_deg"]


@pytest.mark.parametrize("name", ["ltvmpc", "t-ltvmpc", "ft-ltvmpc"])
def test_vbr_controllers_track_lateral_position_and_heading_together_on_every_seed(case2, name):
    for by in case2.values():
        m = by[name]
        assert m["lateral_error_max_m"] < 0.15      # paper Case 1 @ 8 m/s: 0.15 m
        assert m["heading_error_max_deg"] < 5.0     # paper: 7 deg
        assert m["solver_failures"] == 0


def test_filtered_tube_is_smoother_than_raw_tube_and_ltvmpc(case2, case3):
    for runs in (case2, case3):
        assert win_rate(runs, "ft-ltvmpc", "t-ltvmpc", "input_smoothness_sigma_avg") >= WIN_SHARE
        assert win_rate(runs, "ft-ltvmpc", "ltvmpc", "input_smoothness_sigma_avg") >= WIN_SHARE


@pytest.mark.parametrize("name", ["t-ltvmpc", "ft-ltvmpc"])
def test_tube_variants_beat_ltvmpc_on_the_median_heading_error_in_case3(case3, name):
    assert win_rate(case3, name, "ltvmpc", "heading_error_median_deg") >= WIN_SHARE


def test_filtered_tube_beats_ltvmpc_on_the_median_lateral_error_in_case3(case3):
    # the paper's claim (-61.3 %; ours smaller, docs/results.md); with the paper's tube (no nominal
    # correction) it lost by this rule (win rate 0.25 on these seeds)
    assert win_rate(case3, "ft-ltvmpc", "ltvmpc", "lateral_error_median_m") >= WIN_SHARE


def test_filtered_tube_keeps_the_max_lateral_error_within_10_percent_with_softer_tires(case1_soft):
    # issue 13's target where the model is most wrong; the paper's tube missed it on every seed
    # (FT 2.2x LTVMPC's max)
    for by in case1_soft.values():
        assert by["ft-ltvmpc"]["lateral_error_max_m"] <= 1.1 * by["ltvmpc"]["lateral_error_max_m"]
