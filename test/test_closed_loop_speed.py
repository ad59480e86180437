"""benchmarks.closed_loop_speed --quick: every section runs and reports its figures (no timing asserted)."""
import json

from benchmarks import closed_loop_speed


def test_quick_run_reports_every_figure(tmp_path, capsys):
    assert closed_loop_speed.main(["--out", str(tmp_path), "--quick", "--reference"]) == 0
    report = json.loads((tmp_path / closed_loop_speed.RESULT_FILE).read_text())
    plant = report["plant"]
    for key in ("rhs_reference_us", "rhs_compiled_us", "step_reference_us", "step_compiled_us"):
        assert plant[key]["median"] > 0.0 and plant[key]["samples"] > 0, key
    assert report["jit"]["default_cache"]["first_plant_s"] > 0.0
    closed = report["closed_loop"]
    run = closed["runs"][0]
    assert run["plant_rhs"] == "numba" and run["steps"] == 200 and run["sim_time_s"] == 4.0
    assert run["realtime_factor"] > 0.0 and run["realtime_factor_cpu"] > 0.0
    # the reference plant drives the same loop to the same metrics (floating-point differences only)
    assert closed["reference"]["plant_rhs"] == "python"
    assert closed["reference"]["metric_difference"]["largest_relative"] < 1e-6
    assert report["cli"]["awoisv-sim"]["import_s"] > 0.0
    assert len(report["python_speed_ms"]) == 2 and min(report["python_speed_ms"]) > 0.0
    from importlib import metadata
    assert report["machine"]["libraries"]["numpy"] == metadata.version("numpy")   # figures comparable by version
    assert report["machine"]["libraries"]["osqp"] == metadata.version("osqp")
    ctrl = report["controllers"]
    assert set(ctrl["controllers"]) == {"ltvmpc", "ft-ltvmpc", "nmpc"}
    assert ctrl["controllers"]["ft-ltvmpc"]["samples"] == 60
    assert set(ctrl["targets"]) == {"step_time_median_ms", "step_time_p99_ms", "speedup_vs_nmpc"}
    printed = capsys.readouterr().out
    for text in ("python speed sum(range(10**6))", f"numpy {metadata.version('numpy')}",
                 "reference (Python)", "real-time factor (wall)", "target >= 25x",
                 "--help", "speedup_vs_nmpc >= 25"):
        assert text in printed, text
