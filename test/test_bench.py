"""Controller benchmark (awoisv_ros.closed_loop.bench) and the benchmarks.run registry: outputs only,
no timing assertions."""
import json
import sys
from dataclasses import replace

import pytest

import benchmarks.run
from awoisv_ros.closed_loop import bench
from awoisv_ros.control import MeasuredState, MpcConfig
from awoisv_ros.frenet import load_scenario
from awoisv_ros.sim import PlantConfig
from awoisv_ros.vehicle import VehicleParams


def test_bench_writes_json_with_expected_keys(tmp_path):
    rc = bench.main(["--out", str(tmp_path), "--steps", "60", "--controllers", "ltvmpc", "ft-ltvmpc", "--quiet",
                     "--repeats", "2"])
    assert rc == 0
    report = json.loads((tmp_path / bench.RESULT_FILE).read_text())
    machine = report["machine"]
    assert machine["cpu_count"] >= 1 and machine["python"].startswith("3.")
    assert len(machine["load_average"]) == 3
    assert len(report["python_speed_ms"]) == 2 and min(report["python_speed_ms"]) > 0.0   # the gauge, start and end
    assert report["recording"] == {"scenario": "case2", "speed_mps": 5.0, "controller": "ltvmpc",
                                   "steps_recorded": 80, "warmup_dropped": 20, "timed_steps": 60,
                                   "sim_time_s": pytest.approx(1.6), "measurement_noise": True}
    assert set(report["controllers"]) == {"ltvmpc", "ft-ltvmpc"}
    assert report["timing"] == {"repeats": 2, "block": 1, "interleaved": True}
    assert len(report["runs"]) == 2 and all(set(run) == {"ltvmpc", "ft-ltvmpc"} for run in report["runs"])
    for name, entry in report["controllers"].items():
        assert entry["status"] == "ok" and entry["samples"] == 60 and entry["runs"] == 2
        runs = [run[name]["step_time_ms"]["median"] for run in report["runs"]]
        assert entry["per_run"]["step_time_ms.median"] == runs
        assert entry["spread"]["step_time_ms.median"] == [min(runs), max(runs)]
        for group in ("step_time_ms", "wall_time_ms", "solve_time_ms"):
            stats = entry[group]
            assert 0 <= stats["median"] <= stats["p99"] <= stats["max"], group
        # the call's wall time encloses the controller's own step time, sample by sample
        assert entry["wall_time_ms"]["median"] >= entry["step_time_ms"]["median"]
        assert 0 <= entry["iterations"]["median"] <= entry["iterations"]["max"]
        assert entry["step_median_ratio_to_nmpc"] is None and entry["speedup_vs_nmpc"] is None
    targets = report["targets"]["ft-ltvmpc"]
    assert set(targets) == set(bench.TARGETS)
    assert targets["step_time_median_ms"]["runs"] == 2
    assert targets["speedup_vs_nmpc"]["met"] is None  # NMPC not timed
    assert targets["step_time_median_ms"]["value"] == report["controllers"]["ft-ltvmpc"]["step_time_ms"]["median"]


def test_record_inputs_returns_the_controllers_inputs():
    vehicle, mpc = VehicleParams.default(), MpcConfig.from_yaml()
    pairs = bench.record_inputs(load_scenario("case2", speed=5.0), "ltvmpc", 30, vehicle, mpc, PlantConfig.from_yaml())
    assert len(pairs) == 30
    assert all(isinstance(m, MeasuredState) for m, _ in pairs)
    assert all(ref.kappa.size == mpc.horizon + 1 for _, ref in pairs)
    assert pairs[-1][0].s > pairs[0][0].s  # moving forward along the path
    with pytest.raises(ValueError, match="steps"):
        bench.record_inputs(_short_scenario(), "ltvmpc", 100, vehicle, mpc, PlantConfig.from_yaml())


def _short_scenario():
    """case2 ending after 4 m of path (about 40 control steps at 5 m/s)."""
    return replace(load_scenario("case2", speed=5.0), stop_s=4.0)


def test_nmpc_ratios_targets_and_skip(monkeypatch):
    def timed(median, p99):
        return {"status": "ok", "step_time_ms": {"median": median, "p99": p99, "max": p99}}
    results = {"ft-ltvmpc": timed(2.0, 3.0), "ltvmpc": timed(1.0, 2.0), "nmpc": timed(50.0, 80.0)}
    bench.add_nmpc_ratios(results)
    assert results["ft-ltvmpc"]["step_median_ratio_to_nmpc"] == pytest.approx(0.04)
    assert results["ft-ltvmpc"]["speedup_vs_nmpc"] == pytest.approx(25.0)
    assert results["nmpc"]["speedup_vs_nmpc"] == pytest.approx(1.0)
    targets = bench.check_targets(results)
    assert targets["step_time_median_ms"]["met"] is False   # 2.0 > 0.5
    assert targets["step_time_p99_ms"]["met"] is False      # 3.0 > 1.0
    assert targets["speedup_vs_nmpc"]["met"] is True        # 25 >= 25
    table = bench.format_table({"nmpc": {"status": "skipped", "reason": "no module"}}, targets)
    assert "nmpc       skipped: no module" in table and "speedup_vs_nmpc >= 25: 25.000 (met)" in table

    def missing(name, vehicle, config=None):
        raise ModuleNotFoundError("No module named 'awoisv_ros.control.nmpc'")
    monkeypatch.setattr(bench, "make_controller", missing)
    entry = bench.time_controller("nmpc", [], 0, VehicleParams.default(), MpcConfig())
    assert entry["status"] == "skipped" and "nmpc" in entry["reason"]


def test_interleaved_timing_replays_every_pair_into_every_controller(monkeypatch):
    """Each controller sees the recorded pairs in order, in blocks taken in turn (rotating order)."""
    calls = []

    class Fake:
        def __init__(self, name):
            self.name = name

        def step(self, measured, reference):
            calls.append((self.name, measured))

            class Cmd:
                step_time_s, solve_time_s, iterations = 1e-3, 5e-4, 3
                status = type("S", (), {"value": "solved"})()
            return Cmd()

    monkeypatch.setattr(bench, "make_controller", lambda name, vehicle, config=None: Fake(name))
    pairs = [(i, None) for i in range(7)]
    results = bench.time_controllers(["a", "b"], pairs, 2, None, None, block=2)
    assert [m for n, m in calls if n == "a"] == list(range(7)) == [m for n, m in calls if n == "b"]
    assert [n for n, _ in calls][:8] == ["a", "a", "b", "b", "b", "b", "a", "a"]  # order rotates per block
    assert results["a"]["samples"] == results["b"]["samples"] == 5
    assert results["a"]["step_time_ms"]["median"] == pytest.approx(1.0)


@pytest.mark.parametrize("args", [["--steps", "0"], ["--warmup", "-1"], ["--repeats", "0"], ["--block", "0"],
                                  ["--steps", "4"], ["--controllers", "pid"],
                                  ["--speed", "0"]])
def test_bench_bad_arguments_exit_2(tmp_path, args):
    with pytest.raises(SystemExit) as exc:
        bench.main(["--out", str(tmp_path / "never")] + args)
    assert exc.value.code == 2
    assert not (tmp_path / "never").exists()


def test_run_registry_runs_present_modules_and_skips_missing(tmp_path, monkeypatch, capsys):
    (tmp_path / "fake_bench.py").write_text(
        "from pathlib import Path\n"
        "def main(argv):\n"
        "    out = Path(argv[argv.index('--out') + 1])\n"
        "    out.mkdir(parents=True, exist_ok=True)\n"
        "    (out / 'fake.json').write_text('{}')\n"
        "    return 0\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(benchmarks.run, "BENCHMARKS", ("fake_bench", "benchmarks.not_there", "nopkg.bench"))
    out = tmp_path / "out"
    assert benchmarks.run.main(["--out", str(out)]) == 0
    assert (out / "fake.json").read_text() == "{}"
    printed = capsys.readouterr().out
    assert "benchmarks.not_there: skipped" in printed and "nopkg.bench: skipped" in printed
    sys.modules.pop("fake_bench", None)
