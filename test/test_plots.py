"""Figures (awoisv_ros.plotting through closed_loop.plots, bag.report and awoisv-compare) and the
scenario-time progress bar: titles, legends, reference lines and files, checked on the matplotlib
figure objects of short closed-loop runs."""
import csv
import io
import json

import numpy as np
import pytest
import yaml

from awoisv_ros import compare, plotting
from awoisv_ros.closed_loop import plots
from awoisv_ros.closed_loop.runner import simulate
from awoisv_ros.frenet import load_scenario
from awoisv_ros.progress import ScenarioProgress

DURATION = 1.0   # s of case1 per run: 50 control steps
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs():
    scenario = load_scenario("case1")
    return scenario, {c: simulate(scenario, c, duration=DURATION, progress=False) for c in ("ft-ltvmpc", "ltvmpc")}


def _legend_texts(ax) -> list[str]:
    legend = ax.get_legend()
    return [t.get_text() for t in legend.get_texts()] if legend else []


def _all_texts(fig) -> str:
    parts = [t.get_text() for t in fig.texts]
    if fig._suptitle is not None:
        parts.append(fig._suptitle.get_text())
    for ax in fig.axes:
        parts += [ax.get_title(), ax.get_xlabel(), ax.get_ylabel(), *_legend_texts(ax)]
        parts += [t.get_text() for t in ax.texts]
    return "\n".join(parts)


def _is_png(path):
    return path.is_file() and path.read_bytes()[:8] == PNG_MAGIC


def _write_sim_dir(result, directory):
    """What awoisv-sim writes for the data (timeseries.csv, metrics.json), without the figures."""
    directory.mkdir(parents=True)
    result.to_csv(directory / "timeseries.csv")
    (directory / "metrics.json").write_text(json.dumps(result.metrics))
    return directory


def test_one_run_figures_name_scenario_and_controller_with_units(runs):
    scenario, results = runs
    run = [plots.run_data(results["ft-ltvmpc"], scenario.path)]
    figures = [plotting.trajectory_figure(run), plotting.errors_figure(run), plotting.heading_figure(run),
               plotting.sideslip_yaw_figure(run), plotting.inputs_figure(run), plotting.solver_figure(run),
               plotting.speed_figure(run), plotting.error_boxes_figure(run), plotting.wheels_figure(run[0])]
    for fig in figures:
        text = _all_texts(fig)
        assert "case1 / FT-LTVMPC" in text, text
        assert "(rad" not in text and "(m)" not in text   # one unit style: [unit]
        plotting.plt.close(fig)
    errors = plotting.errors_figure(run)
    assert [ax.get_ylabel() for ax in errors.axes] == [plotting.LABELS["d"], plotting.LABELS["heading_error"]]
    assert "[deg]" in errors.axes[1].get_ylabel() and errors.axes[1].get_xlabel() == "time t [s]"


def test_wheel_figure_has_a_legend_per_axle_and_side_with_commanded_and_actual(runs):
    scenario, results = runs
    result = results["ft-ltvmpc"]
    fig = plotting.wheels_figure(plots.run_data(result, scenario.path))
    assert len(fig.axes) == 8
    for j, ax in enumerate(fig.axes):
        side = "left" if j % 2 == 0 else "right"
        assert _legend_texts(ax) == [f"axle {j // 2 + 1} {side}: commanded", f"axle {j // 2 + 1} {side}: actual"]
        commanded, actual = ax.get_lines()
        np.testing.assert_allclose(commanded.get_ydata(), np.degrees(result.series["wheel_cmd"][:, j]))
        np.testing.assert_allclose(actual.get_ydata(), np.degrees(result.series["wheel_actual"][:, j]))
    plotting.plt.close(fig)


def test_solver_figure_draws_the_control_period_line(runs):
    scenario, results = runs
    fig = plotting.solver_figure([plots.run_data(results["ft-ltvmpc"], scenario.path, control_period_s=0.02)])
    ax = fig.axes[0]
    period = [line for line in ax.get_lines() if line.get_label() == "control period 20 ms"]
    assert len(period) == 1 and np.all(np.asarray(period[0].get_ydata()) == 20.0)
    assert "control period 20 ms" in _legend_texts(ax) and ax.get_yscale() == "log"
    assert any("steps > 20 ms" in t for t in _legend_texts(ax))
    plotting.plt.close(fig)


def test_trajectory_shows_reference_modes_start_end_and_a_zoom_inset(runs):
    scenario, results = runs
    fig = plotting.trajectory_figure([plots.run_data(results["ft-ltvmpc"], scenario.path)])
    ax = fig.axes[0]
    legend = _legend_texts(ax)
    assert "reference" in legend and "start" in legend and any(t.startswith("end (t = ") for t in legend)
    modes = {t.get_text() for t in ax.texts}
    assert {"LoSDM", "LoSM"} <= modes      # case1: lead-in, heading ramp, sinusoid, ...
    assert len(ax.child_axes) == 1 and "zoom at max |d|" in ax.child_axes[0].get_title()
    assert fig.axes[-1].get_ylabel() == plotting.LABELS["abs_d"]   # colour bar of the error-coloured path
    assert "max |d| = " in ax.get_title()
    plotting.plt.close(fig)
    spans = plotting.motion_mode_spans(scenario.path)
    assert spans[0][0] == 0.0 and spans[-1][1] == pytest.approx(scenario.path.length)
    assert all(a[2] != b[2] for a, b in zip(spans, spans[1:]))   # consecutive equal modes merged


def test_box_plots_show_outliers_the_maximum_and_state_the_whisker_rule(runs):
    scenario, results = runs
    data = [plots.run_data(results[c], scenario.path, label=c) for c in results]
    for fig in (plotting.error_boxes_figure(data), plotting.solver_boxes_figure(data)):
        assert plotting.WHISKER_RULE in [t.get_text() for t in fig.texts]
        ax = fig.axes[0]
        fliers = [line for line in ax.get_lines() if line.get_marker() == "."]
        assert len(fliers) == 2          # one outlier series per run, shown (showfliers)
        peaks = [line for line in ax.get_lines() if line.get_marker() == "D"]
        assert len(peaks) == 2
        plotting.plt.close(fig)
    fig = plotting.error_boxes_figure(data)
    peaks = [line.get_ydata()[0] for line in fig.axes[0].get_lines() if line.get_marker() == "D"]
    assert peaks == pytest.approx([results[c].metrics["lateral_error_max_m"] for c in results])
    plotting.plt.close(fig)


def test_overlay_of_two_runs_has_one_colour_and_legend_entry_each(runs):
    scenario, results = runs
    data = [plots.run_data(results[c], scenario.path) for c in ("ft-ltvmpc", "ltvmpc")]
    fig = plotting.compare_figure(data)
    assert fig.axes[0].get_title() == "case1 / FT-LTVMPC, LTVMPC: comparison"
    assert _legend_texts(fig.axes[0]) == ["FT-LTVMPC", "LTVMPC"]
    colours = [line.get_color() for line in fig.axes[0].get_lines()[:2]]
    assert colours == [plotting.CONTROLLER_COLORS["ft-ltvmpc"], plotting.CONTROLLER_COLORS["ltvmpc"]]
    assert [ax.get_ylabel() for ax in fig.axes[:4]] == [plotting.LABELS[k] for k in
                                                         ("d", "heading_error", "theta_R", "beta_R")]
    assert "control period 20 ms" in _legend_texts(fig.axes[4])
    plotting.plt.close(fig)


def test_plot_run_and_case_figures_write_pngs(runs, tmp_path):
    scenario, results = runs
    (tmp_path / "run").mkdir()
    files = plots.plot_run(results["ft-ltvmpc"], scenario.path, tmp_path / "run")
    assert [f.stem for f in files] == list(plots.RUN_FIGURES) and all(_is_png(f) for f in files)
    labelled = {"FT-LTVMPC": results["ft-ltvmpc"], "LTVMPC": results["ltvmpc"]}
    for f in (plots.plot_reference(scenario.path, tmp_path / "ref.png", "case1"),
              plots.plot_paths(labelled, scenario.path, tmp_path / "paths.png"),
              plots.plot_wheel_angles(labelled, tmp_path / "wheels.png"),
              plots.plot_inputs(labelled, tmp_path / "inputs.png")):
        assert _is_png(f)


def test_compare_overlays_two_sim_runs(runs, tmp_path, capsys):
    _, results = runs
    dirs = [_write_sim_dir(results[c], tmp_path / c) for c in ("ft-ltvmpc", "ltvmpc")]
    out = tmp_path / "cmp"
    assert compare.main([str(d) for d in dirs] + ["--out", str(out)]) == 0
    for name in ("compare", "trajectory", "error_boxes", "solver_boxes"):
        assert _is_png(out / f"{name}.png"), name
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["label"] for r in rows] == ["FT-LTVMPC", "LTVMPC"] and {r["kind"] for r in rows} == {"sim"}
    for row, c in zip(rows, ("ft-ltvmpc", "ltvmpc")):
        assert float(row["lateral_error_max_m"]) == pytest.approx(results[c].metrics["lateral_error_max_m"], rel=1e-5)
        assert int(row["samples"]) == results[c].metrics["samples"]
    loaded, kind = compare.load(dirs[0])
    assert kind == "sim" and loaded.path is not None
    np.testing.assert_allclose(loaded.series["wheel_actual"], results["ft-ltvmpc"].series["wheel_actual"], rtol=1e-5,
                               atol=1e-8)


def test_compare_labels_repeated_controllers_apart_and_rejects_unknown_inputs(runs, tmp_path, capsys):
    _, results = runs
    a = _write_sim_dir(results["ltvmpc"], tmp_path / "a")
    b = _write_sim_dir(results["ltvmpc"], tmp_path / "b")
    assert compare.main([str(a), str(b), "--out", str(tmp_path / "o")]) == 0
    with open(tmp_path / "o" / "summary.csv") as fh:
        assert [r["label"] for r in csv.DictReader(fh)] == ["LTVMPC (sim) #1", "LTVMPC (sim) #2"]
    (tmp_path / "empty").mkdir()
    assert compare.main([str(a), str(tmp_path / "empty"), "--out", str(tmp_path / "o2")]) == 2
    assert "neither an awoisv-sim output directory" in capsys.readouterr().err


# ------------------------------------------------------------------------------------ bags
def _write_bag(result, bag_dir, controller):
    """A recorder-style bag of an offline run: the topics the report and the plots read, in the
    layouts of nodes/conversions.py (messages built and serialized with the rosbags typestore)."""
    from awoisv_ros.bag.writer import TYPESTORE, BagWriter

    T = TYPESTORE.types
    s = result.series
    n_axles = s["wheel_cmd"].shape[1] // 2
    names = [f"axle{i}_{side}_steer" for i in range(1, n_axles + 1) for side in ("left", "right")]

    def header(t_ns, frame="odom"):
        return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9,
                                                                                 nanosec=t_ns % 10**9), frame_id=frame)

    def odometry(t_ns, x, y, yaw, vx, vy, r):
        vec, zero36 = T["geometry_msgs/msg/Vector3"], np.zeros(36)
        pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                           orientation=T["geometry_msgs/msg/Quaternion"](
                                               x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2)))
        twist = T["geometry_msgs/msg/Twist"](linear=vec(x=vx, y=vy, z=0.0), angular=vec(x=0.0, y=0.0, z=r))
        return T["nav_msgs/msg/Odometry"](header=header(t_ns), child_frame_id="base_link",
                                          pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=zero36),
                                          twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist,
                                                                                           covariance=zero36))

    def joints(t_ns, position):
        return T["sensor_msgs/msg/JointState"](header=header(t_ns, ""), name=names, position=np.asarray(position),
                                               velocity=np.zeros(len(names)), effort=np.zeros(0))

    def vector(t_ns, x, y):
        return T["geometry_msgs/msg/Vector3Stamped"](header=header(t_ns, "base_link"),
                                                     vector=T["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0))

    def status(t_ns, k):
        kv = T["diagnostic_msgs/msg/KeyValue"]
        values = {"status": result.statuses[k], "iterations": str(int(s["iterations"][k])),
                  "solve_time_ms": str(float(s["solve_time_s"][k] * 1e3)),
                  "step_time_ms": str(float(s["step_time_s"][k] * 1e3))}
        st = T["diagnostic_msgs/msg/DiagnosticStatus"](level=0, name="mpc_solver: status",
                                                       message=result.statuses[k], hardware_id="",
                                                       values=[kv(key=a, value=b) for a, b in values.items()])
        return T["diagnostic_msgs/msg/DiagnosticArray"](header=header(t_ns, ""), status=[st])

    types = {"/awoisv/ground_truth": "nav_msgs/msg/Odometry",
             "/awoisv/mpc_status": "diagnostic_msgs/msg/DiagnosticArray",
             "/awoisv/wheel_cmd": "sensor_msgs/msg/JointState", "/awoisv/wheel_state": "sensor_msgs/msg/JointState",
             "/awoisv/steer_cmd": "geometry_msgs/msg/Vector3Stamped",
             "/awoisv/speed_cmd": "geometry_msgs/msg/Vector3Stamped"}
    with BagWriter(bag_dir) as bag:
        for topic, msgtype in types.items():
            bag.add_topic(topic, msgtype)
        for key, value in (("scenario", result.scenario), ("controller", controller), ("duration", DURATION)):
            bag.set_metadata(key, value)
        for k in range(s["t"].size):
            t_ns = int(round(s["t"][k] * 1e9))
            vx, vy = s["v"][k] * np.cos(s["beta"][k]), s["v"][k] * np.sin(s["beta"][k])
            msgs = {"/awoisv/ground_truth": odometry(t_ns, s["x"][k], s["y"][k], s["psi"][k], vx, vy, s["r"][k]),
                    "/awoisv/mpc_status": status(t_ns, k), "/awoisv/wheel_cmd": joints(t_ns, s["wheel_cmd"][k]),
                    "/awoisv/wheel_state": joints(t_ns, s["wheel_actual"][k]),
                    "/awoisv/steer_cmd": vector(t_ns, s["theta_R"][k], s["beta_R"][k]),
                    "/awoisv/speed_cmd": vector(t_ns, s["v_ref"][k], 1.0)}
            for topic, msg in msgs.items():
                bag.write(topic, t_ns, TYPESTORE.serialize_cdr(msg, types[topic]))
    return bag_dir


def test_report_plots_of_a_bag_show_commanded_and_actual_wheels_and_the_inputs(runs, tmp_path):
    from awoisv_ros.bag.reader import read_run
    from awoisv_ros.bag.report import BAG_FIGURES, report, run_data, step_table

    scenario, results = runs
    result = results["ft-ltvmpc"]
    bag = _write_bag(result, tmp_path / "bag", "ft-ltvmpc")
    metrics = report(bag, tmp_path / "report")
    assert metrics["plots"] == [f"{name}.png" for name in BAG_FIGURES]
    assert all(_is_png(tmp_path / "report" / p) for p in metrics["plots"])
    run = read_run(bag)
    data = run_data(run, step_table(run, scenario, DURATION), scenario)
    assert data.scenario == "case1" and data.controller == "ft-ltvmpc" and data.control_period_s == 0.02
    np.testing.assert_allclose(data.series["wheel_actual"], result.series["wheel_actual"], atol=1e-12)
    np.testing.assert_allclose(data.series["theta_R"], result.series["theta_R"], atol=1e-12)
    fig = plotting.wheels_figure(data)
    assert _legend_texts(fig.axes[3]) == ["axle 2 right: commanded", "axle 2 right: actual"]
    assert "case1 / FT-LTVMPC" in fig._suptitle.get_text()
    plotting.plt.close(fig)


def test_compare_overlays_a_sim_run_and_a_bag(runs, tmp_path):
    _, results = runs
    sim = _write_sim_dir(results["ltvmpc"], tmp_path / "sim")
    bag = _write_bag(results["ft-ltvmpc"], tmp_path / "bag", "ft-ltvmpc")
    out = tmp_path / "cmp"
    assert compare.main([str(sim), str(bag), "--out", str(out), "--labels", "LTVMPC offline", "FT-LTVMPC HIL"]) == 0
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["label"], r["kind"]) for r in rows] == [("LTVMPC offline", "sim"), ("FT-LTVMPC HIL", "bag")]
    # the bag's errors are re-projected from the recorded true pose: the same as the offline run's
    assert float(rows[1]["lateral_error_max_m"]) == pytest.approx(results["ft-ltvmpc"].metrics["lateral_error_max_m"],
                                                                  abs=1e-6)
    assert _is_png(out / "compare.png")


# ------------------------------------------------------------------------------------ progress
def test_progress_bar_is_finished_and_says_why_when_the_run_ends_early():
    out = io.StringIO()
    bar = ScenarioProgress(10.0, "demo", True, file=out, limit_s=15.0)
    for t in np.arange(0.0, 6.7, 0.1):
        bar.update(t)
    bar.finish("end of path reached")
    final = out.getvalue().split("\r")[-1]
    assert "100%" in final and "end of path reached at t = 6.6 s" in final and "real time" in final
    stopped = io.StringIO()
    bar = ScenarioProgress(10.0, "demo", True, file=stopped)
    bar.update(4.0)
    bar.finish("stopped before the end", complete=False)
    assert " 40%" in stopped.getvalue().split("\r")[-1]
    quiet = io.StringIO()
    ScenarioProgress(10.0, "demo", None, file=quiet).finish("x")    # not a terminal: nothing written
    assert quiet.getvalue() == ""


def test_sim_bar_reaches_its_end_when_the_scenario_ends_before_its_time_limit(tmp_path, capsys):
    spec = {"name": "short_straight", "description": "6 m straight", "speed": 3.0, "ds": 0.05,
            "start": {"x": 0.0, "y": 0.0, "heading_deg": 0.0}, "initial": {"s": 0.0, "d": 0.0, "e_psi_deg": 0.0},
            "stop": {"at": "end_of_path", "time_factor": 1.5}, "segments": [{"type": "straight", "length": 6.0}]}
    (tmp_path / "short.yaml").write_text(yaml.safe_dump(spec))
    scenario = load_scenario(tmp_path / "short.yaml")
    result = simulate(scenario, "ltvmpc", progress=True)
    assert result.metrics["duration_s"] < 0.9 * scenario.max_time          # ended at the end of the path
    final = capsys.readouterr().err.split("\r")[-1]
    assert "100%" in final and "end of path reached" in final, final
