"""`awoisv-campaign SPEC.yaml`: robustness campaign of controllers x scenarios x noise seeds x
truth-plant perturbations on dask.distributed, with paired win rates against a baseline.

Every run is one closed loop (runner.simulate) against the truth plant. A finished run is stored at
once as DIR/runs/<key>.json (its full run spec, the noise seed, the metrics and the status), so an
interrupted campaign resumes where it stopped: a run whose file holds the same run spec and status
ok is not run again. At the end (also after a resume) the campaign writes DIR/summary.md,
summary.json and box plots per perturbation, and prints the summary:
- per controller and metric: median, IQR (25-75 %) and max over all its runs;
- paired comparisons against the baseline controller on the same (scenario, perturbation, seed):
  win rate (controller <= baseline x (1 + tolerance), strictly below for tolerance 0) with a
  bootstrap 95 % interval (scipy.stats.bootstrap, percentile method), and the median relative change;
  over all pairs, per scenario and per perturbation.

Perturbations (each key optional, applied to the plant file's values):
  mass, yaw_inertia, cornering_stiffness, friction: factors on the plant's parameter-error scales;
  steer_time_constant (s), steer_rate_max (deg/s): the truth plant's steering actuators;
  transport_delay_steps: control periods between controller output and plant input;
  noise_scale: factor on every measurement-noise standard deviation.
Workers: a LocalCluster on this machine by default (processes, threads_per_worker 1, bound to
127.0.0.1, no dashboard) or an existing cluster by --scheduler ADDRESS.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from ..control import CONTROLLER_NAMES, MpcConfig
from ..control.config import default_mpc_file
from ..resources import config_file
from ..sim import PlantConfig
from ..sim.config import default_plant_file
from ..vehicle import VehicleParams, default_vehicle_file

DEFAULT_SPEC = "campaign_default.yaml"   # found by resources.config_file
PLANT_FACTORS = {"mass": "mass_scale", "yaw_inertia": "yaw_inertia_scale",
                 "cornering_stiffness": "cornering_stiffness_scale", "friction": "friction_scale"}
NOISE_FIELDS = ("noise_position", "noise_heading", "noise_sideslip", "noise_yaw_rate", "noise_speed",
                "noise_wheel_angle", "noise_wheel_speed")
PERTURBATION_KEYS = (*PLANT_FACTORS, "steer_time_constant", "steer_rate_max", "transport_delay_steps",
                     "noise_scale")
DEFAULT_METRICS = ("lateral_error_median_m", "lateral_error_max_m", "heading_error_median_deg",
                   "heading_error_max_deg", "input_smoothness_sigma_avg", "solver_failures")
DEFAULT_COMPARISONS = ({"metric": "lateral_error_median_m", "tolerance": 0.0},
                       {"metric": "heading_error_median_deg", "tolerance": 0.0},
                       {"metric": "lateral_error_max_m", "tolerance": 0.10},
                       {"metric": "input_smoothness_sigma_avg", "tolerance": 0.0})
BOOTSTRAP_RESAMPLES = 2000
_LABEL = re.compile(r"^[A-Za-z0-9_.+-]+$")


# ---- spec --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Campaign:
    """A parsed campaign spec: every run is controllers x scenarios x perturbations x seeds."""

    name: str
    baseline: str
    controllers: dict      # label -> {"controller": name, "mpc": {overrides}}
    scenarios: dict        # label -> {"scenario": name, "speed": float | None}
    perturbations: dict    # label -> {key: value}
    seeds: tuple
    duration: float | None
    metrics: tuple
    comparisons: tuple
    files: dict            # vehicle, mpc_config, plant_config paths (str)

    def runs(self) -> list[dict]:
        """The run specs (plain dicts: stored with each result and compared on resume)."""
        out = []
        for s_label, scen in self.scenarios.items():
            for p_label, pert in self.perturbations.items():
                for seed in self.seeds:
                    for c_label, ctrl in self.controllers.items():
                        run = {"scenario_label": s_label, **scen, "perturbation": p_label,
                               "perturbation_values": dict(pert), "seed": int(seed),
                               "controller_label": c_label, "controller": ctrl["controller"],
                               "mpc_overrides": dict(ctrl["mpc"]), "duration": self.duration,
                               "files": dict(self.files)}
                        run["key"] = run_key(run)
                        out.append(run)
        return out


def run_key(run: dict) -> str:
    return f"{run['scenario_label']}__{run['perturbation']}__seed{run['seed']}__{run['controller_label']}"


def _label(kind: str, label) -> str:
    if not isinstance(label, str) or not _LABEL.match(label):
        raise ValueError(f"{kind}: label {label!r} must be letters, digits or _ . + -")
    return label


def _seeds(value) -> tuple:
    if isinstance(value, dict) and set(value) <= {"count", "first"}:
        first, count = int(value.get("first", 0)), int(value.get("count", 0))
        value = list(range(first, first + count))
    if not isinstance(value, list) or not value:
        raise ValueError("seeds: a non-empty list of integers >= 0 or {first: F, count: N}")
    for s in value:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise ValueError(f"seeds: integers >= 0 required, got {s!r}")
    return tuple(value)


def _perturbation(label: str, values) -> dict:
    values = values or {}
    if not isinstance(values, dict):
        raise ValueError(f"perturbations.{label}: a mapping of {', '.join(PERTURBATION_KEYS)}")
    unknown = sorted(set(values) - set(PERTURBATION_KEYS))
    if unknown:
        raise ValueError(f"perturbations.{label}: unknown key(s) {', '.join(unknown)} "
                         f"(known: {', '.join(PERTURBATION_KEYS)})")
    out = {}
    for key, value in values.items():
        if key == "transport_delay_steps":
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"perturbations.{label}.{key}: an integer >= 0, got {value!r}")
            out[key] = value
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"perturbations.{label}.{key}: not a number ({value!r})") from None
        if not math.isfinite(number) or number < 0 or (number == 0 and key != "noise_scale"):
            raise ValueError(f"perturbations.{label}.{key}: must be finite and > 0 (noise_scale >= 0)")
        out[key] = number
    return out


def _check_entry(where: str, entry, keys: tuple[str, ...], hint: str = "") -> None:
    """A spec entry must be a mapping with only `keys` (ValueError naming `where` otherwise)."""
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: a mapping with the keys {', '.join(keys)}")
    stray = sorted(map(str, set(entry) - set(keys)))
    if stray:
        raise ValueError(f"{where}: unknown key(s) {', '.join(stray)} (keys: {', '.join(keys)}"
                         + (f"; {hint})" if hint else ")"))


def load_campaign(path: str | Path, quick: bool = False) -> Campaign:
    """Parse a campaign YAML (top-level `campaign:` mapping); `quick` applies its `quick:` block
    (any of seeds, duration, scenarios, perturbations replaced). ValueError on bad content."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"cannot read campaign file {path}: {exc}") from None
    if not isinstance(data, dict) or not isinstance(data.get("campaign"), dict):
        raise ValueError(f"{path}: expected a top-level 'campaign:' mapping")
    spec = dict(data["campaign"])
    quick_block = spec.pop("quick", None) or {}
    if quick:
        if not isinstance(quick_block, dict):
            raise ValueError("quick: a mapping of seeds/duration/scenarios/perturbations")
        unknown = sorted(set(quick_block) - {"seeds", "duration", "scenarios", "perturbations"})
        if unknown:
            raise ValueError(f"quick: unknown key(s) {', '.join(unknown)}")
        spec.update(quick_block)
    known = {"name", "baseline", "controllers", "scenarios", "perturbations", "seeds", "duration",
             "metrics", "comparisons", "vehicle", "mpc_config", "plant_config"}
    unknown = sorted(set(spec) - known)
    if unknown:
        raise ValueError(f"campaign: unknown key(s) {', '.join(unknown)}")
    controllers = {}
    raw = spec.get("controllers")
    if isinstance(raw, list):
        raw = {name: {} for name in raw}
    if not isinstance(raw, dict) or not raw:
        raise ValueError("controllers: a list of controller names or a mapping label -> "
                         "{controller: NAME, mpc: {overrides}}")
    for label, entry in raw.items():
        entry = entry or {}
        # e.g. a parameter written next to `controller` instead of under `mpc` is refused
        _check_entry(f"controllers.{label}", entry, ("controller", "mpc"), "config/mpc.yaml parameters go under mpc")
        name = entry.get("controller", label)
        if name not in CONTROLLER_NAMES:
            raise ValueError(f"controllers.{label}: unknown controller {name!r} ({', '.join(CONTROLLER_NAMES)})")
        overrides = entry.get("mpc") or {}
        if not isinstance(overrides, dict):
            raise ValueError(f"controllers.{label}.mpc: a mapping of config/mpc.yaml parameters")
        controllers[_label("controllers", label)] = {"controller": name, "mpc": overrides}
    baseline = spec.get("baseline", next(iter(controllers)))
    if baseline not in controllers:
        raise ValueError(f"baseline: {baseline!r} is not one of the controllers ({', '.join(controllers)})")
    scenarios = {}
    raw = spec.get("scenarios")
    if isinstance(raw, list):
        raw = {name: {} for name in raw}
    if not isinstance(raw, dict) or not raw:
        raise ValueError("scenarios: a list of scenario names or a mapping label -> {scenario: NAME, speed: V}")
    for label, entry in raw.items():
        entry = entry or {}
        _check_entry(f"scenarios.{label}", entry, ("scenario", "speed"))
        speed = entry.get("speed")
        if speed is not None and not (isinstance(speed, (int, float)) and speed > 0):
            raise ValueError(f"scenarios.{label}.speed: a positive number (m/s)")
        scenarios[_label("scenarios", label)] = {"scenario": entry.get("scenario", label),
                                                 "speed": None if speed is None else float(speed)}
    raw = spec.get("perturbations") or {"nominal": {}}
    if not isinstance(raw, dict):
        raise ValueError("perturbations: a mapping label -> {key: value}")
    perturbations = {_label("perturbations", k): _perturbation(k, v) for k, v in raw.items()}
    duration = spec.get("duration")
    if duration is not None and not (isinstance(duration, (int, float)) and duration >= 1.0):
        raise ValueError(f"duration: null (scenario stop rule) or >= 1 s, got {duration!r}")
    comparisons = []
    for c in spec.get("comparisons") or DEFAULT_COMPARISONS:
        if not isinstance(c, dict) or "metric" not in c:
            raise ValueError("comparisons: entries {metric: NAME, tolerance: FRACTION}")
        comparisons.append({"metric": str(c["metric"]), "tolerance": float(c.get("tolerance", 0.0))})
    files = {key: str(spec.get(key) or default()) for key, default in
             (("vehicle", default_vehicle_file), ("mpc_config", default_mpc_file),
              ("plant_config", default_plant_file))}
    camp = Campaign(str(spec.get("name", path.stem)) + ("-quick" if quick else ""), baseline, controllers,
                    scenarios, perturbations, _seeds(spec.get("seeds", [0])),
                    None if duration is None else float(duration),
                    tuple(spec.get("metrics") or DEFAULT_METRICS), tuple(comparisons), files)
    _check_buildable(camp)
    return camp


def _check_buildable(camp: Campaign) -> None:
    """Fail before any run starts when a file, scenario or controller override is bad."""
    from ..frenet import load_scenario
    VehicleParams.from_yaml(camp.files["vehicle"])
    base = MpcConfig.from_yaml(camp.files["mpc_config"])
    PlantConfig.from_yaml(camp.files["plant_config"])
    for label, ctrl in camp.controllers.items():
        try:
            base.replace(**ctrl["mpc"])
        except (TypeError, ValueError) as exc:
            raise ValueError(f"controllers.{label}.mpc: {exc}") from None
    for label, scen in camp.scenarios.items():
        try:
            load_scenario(scen["scenario"], speed=scen["speed"])
        except ValueError as exc:
            raise ValueError(f"scenarios.{label}: {exc}") from None


# ---- one run (executes on a worker) -------------------------------------------------------------
def perturbed_plant(vehicle: VehicleParams, plant: PlantConfig, pert: dict):
    """(plant vehicle, plant config, transport delay steps) for a perturbation."""
    changes = {field: getattr(plant, field) * pert[key] for key, field in PLANT_FACTORS.items() if key in pert}
    if "noise_scale" in pert:
        changes.update({f: getattr(plant, f) * pert["noise_scale"] for f in NOISE_FIELDS})
    vehicle_changes = {}
    if "steer_time_constant" in pert:
        vehicle_changes["steer_time_constant"] = pert["steer_time_constant"] / vehicle.steer_time_constant
    if "steer_rate_max" in pert:
        vehicle_changes["steer_rate_max"] = math.radians(pert["steer_rate_max"]) / vehicle.steer_rate_max
    plant_vehicle = vehicle.scaled(**vehicle_changes) if vehicle_changes else vehicle
    return plant_vehicle, plant.with_changes(**changes) if changes else plant, \
        int(pert.get("transport_delay_steps", 0))


def execute_run(run: dict) -> dict:
    """Simulate one run spec; returns its record (never raises: a failure is a record too)."""
    from ..frenet import load_scenario
    from .runner import simulate
    started = time.perf_counter()
    record = {"run": run, "seed": run["seed"], "status": "ok", "reason": "", "metrics": None}
    try:
        vehicle = VehicleParams.from_yaml(run["files"]["vehicle"])
        mpc = MpcConfig.from_yaml(run["files"]["mpc_config"]).replace(**run["mpc_overrides"])
        plant = PlantConfig.from_yaml(run["files"]["plant_config"]).with_changes(seed=run["seed"])
        plant_vehicle, plant, delay = perturbed_plant(vehicle, plant, run["perturbation_values"])
        scenario = load_scenario(run["scenario"], speed=run["speed"])
        result = simulate(scenario, run["controller"], vehicle=vehicle, mpc_config=mpc, plant_config=plant,
                          duration=run["duration"], progress=False, plant_vehicle=plant_vehicle,
                          transport_delay_steps=delay)
        record["metrics"] = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                             for k, v in result.metrics.items()}
    except Exception as exc:  # noqa: BLE001 - one broken run is recorded, the campaign goes on
        last = traceback.extract_tb(exc.__traceback__)[-1]
        record.update(status="failed",
                      reason=f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})")
    record["wall_time_s"] = round(time.perf_counter() - started, 3)
    return record


# ---- storage -------------------------------------------------------------------------------------
def store(record: dict, runs_dir: Path) -> Path:
    """Write one record atomically (temporary file + rename: a kill leaves no half file)."""
    runs_dir.mkdir(parents=True, exist_ok=True)
    path = runs_dir / f"{record['run']['key']}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(record, indent=1, allow_nan=False) + "\n")
    os.replace(tmp, path)
    return path


def load_finished(runs_dir: Path, runs: list[dict]) -> dict:
    """key -> stored record for the runs already done with the same run spec and status ok."""
    done = {}
    for run in runs:
        path = runs_dir / f"{run['key']}.json"
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(record, dict) and record.get("status") == "ok" and record.get("run") == run:
            done[run["key"]] = record
    return done


# ---- statistics -------------------------------------------------------------------------------------
def distribution(values) -> dict:
    """median, IQR (p25, p75) and max of finite values."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0, "median": None, "p25": None, "p75": None, "max": None}
    p25, med, p75 = np.percentile(v, [25, 50, 75])
    return {"n": int(v.size), "median": float(med), "p25": float(p25), "p75": float(p75), "max": float(v.max())}


def bootstrap_interval(samples, statistic=np.mean, confidence: float = 0.95, seed: int = 0):
    """Percentile bootstrap interval of `statistic` over `samples` (scipy.stats.bootstrap);
    (value, value) when every sample is equal, (nan, nan) for fewer than 2 samples."""
    from scipy.stats import bootstrap
    x = np.asarray(samples, dtype=float)
    if x.size < 2:
        return math.nan, math.nan
    if np.all(x == x[0]):
        value = float(statistic(x))
        return value, value
    res = bootstrap((x,), statistic, confidence_level=confidence, n_resamples=BOOTSTRAP_RESAMPLES,
                    method="percentile", random_state=np.random.default_rng(seed), vectorized=True)
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def paired_wins(values, base_values, tolerance: float = 0.0) -> np.ndarray:
    """1 where value beats the baseline: value < base (tolerance 0) or value <= base (1 + tol)."""
    v, b = np.asarray(values, dtype=float), np.asarray(base_values, dtype=float)
    return (v < b if tolerance == 0.0 else v <= b * (1.0 + tolerance)).astype(float)


def compare(pairs: list[tuple[float, float]], tolerance: float) -> dict:
    """Win rate with its bootstrap 95 % interval and the median relative change (%) with its own."""
    pairs = [(a, b) for a, b in pairs if a is not None and b is not None and math.isfinite(a) and math.isfinite(b)]
    if not pairs:
        return {"n": 0, "win_rate": None, "win_ci": [None, None], "median_change_pct": None,
                "change_ci": [None, None]}
    v, b = np.array(pairs).T
    wins = paired_wins(v, b, tolerance)
    change = 100.0 * (v - b) / np.where(b > 0, b, np.nan)
    change = change[np.isfinite(change)]
    lo, hi = bootstrap_interval(wins)
    c_lo, c_hi = bootstrap_interval(change, np.median) if change.size else (math.nan, math.nan)
    def clean(x):
        return None if x is None or not math.isfinite(x) else float(x)
    return {"n": int(wins.size), "win_rate": float(wins.mean()), "win_ci": [clean(lo), clean(hi)],
            "median_change_pct": clean(float(np.median(change))) if change.size else None,
            "change_ci": [clean(c_lo), clean(c_hi)]}


def summarize(camp: Campaign, records: list[dict]) -> dict:
    """Distributions per controller and paired comparisons with the baseline (all, per scenario,
    per perturbation)."""
    ok = [r for r in records if r["status"] == "ok"]
    summary = {"campaign": camp.name, "baseline": camp.baseline, "runs": len(records),
               "ok": len(ok), "failed": [r["run"]["key"] for r in records if r["status"] != "ok"],
               "distributions": {}, "comparisons": {}}
    for label in camp.controllers:
        mine = [r for r in ok if r["run"]["controller_label"] == label]
        summary["distributions"][label] = {m: distribution(r["metrics"].get(m) for r in mine) for m in camp.metrics}
    by_pair = {}
    for r in ok:
        run = r["run"]
        by_pair.setdefault((run["scenario_label"], run["perturbation"], run["seed"]), {})[run["controller_label"]] = r
    groups = {"all": lambda k: True}
    groups.update({f"scenario={s}": (lambda k, s=s: k[0] == s) for s in camp.scenarios})
    groups.update({f"perturbation={p}": (lambda k, p=p: k[1] == p) for p in camp.perturbations})
    for label in camp.controllers:
        if label == camp.baseline:
            continue
        per = summary["comparisons"][label] = {}
        for comp in camp.comparisons:
            metric, tol = comp["metric"], comp["tolerance"]
            name = metric if tol == 0 else f"{metric} (+{100 * tol:g} %)"
            per[name] = {g: compare([(runs[label]["metrics"].get(metric), runs[camp.baseline]["metrics"].get(metric))
                                     for key, runs in by_pair.items()
                                     if keep(key) and label in runs and camp.baseline in runs], tol)
                         for g, keep in groups.items()}
    return summary


def _f(x, spec=".4g") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def summary_markdown(camp: Campaign, summary: dict, header: dict) -> str:
    lines = [f"# Campaign {camp.name}", ""] + [f"- {k}: {v}" for k, v in header.items()]
    lines += [f"- runs: {summary['runs']} ({summary['ok']} ok, {len(summary['failed'])} failed)", "",
              "## Distributions over all runs (median [p25, p75], max)", "",
              "| controller | " + " | ".join(camp.metrics) + " |", "|---|" + "---|" * len(camp.metrics)]
    for label, dists in summary["distributions"].items():
        cells = [f"{_f(d['median'])} [{_f(d['p25'])}, {_f(d['p75'])}], {_f(d['max'])}" for d in dists.values()]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += ["", f"## Paired against {camp.baseline} (same scenario, perturbation, seed)", "",
              "Win: controller < baseline (tolerance 0) or <= baseline x (1 + tolerance). "
              "Intervals: bootstrap 95 % (percentile).", ""]
    for label, per in summary["comparisons"].items():
        lines += [f"### {label}", "", "| comparison | group | n | win rate [95 % CI] | median change % [95 % CI] |",
                  "|---|---|---|---|---|"]
        for name, groups in per.items():
            for g, c in groups.items():
                lines.append(f"| {name} | {g} | {c['n']} | {_f(c['win_rate'], '.2f')} "
                             f"[{_f(c['win_ci'][0], '.2f')}, {_f(c['win_ci'][1], '.2f')}] | "
                             f"{_f(c['median_change_pct'], '+.1f')} [{_f(c['change_ci'][0], '+.1f')}, "
                             f"{_f(c['change_ci'][1], '+.1f')}] |")
        lines.append("")
    if summary["failed"]:
        lines += ["## Failed runs", ""] + [f"- {k}" for k in summary["failed"]]
    return "\n".join(lines) + "\n"


def plot_boxes(camp: Campaign, records: list[dict], out_dir: Path) -> list[Path]:
    """One figure per metric: a panel per scenario, boxes per perturbation and controller."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ok = [r for r in records if r["status"] == "ok"]
    files = []
    labels, perts = list(camp.controllers), list(camp.perturbations)
    width = 0.8 / len(labels)
    for metric in camp.metrics:
        fig, axes = plt.subplots(len(camp.scenarios), 1, figsize=(max(6, 1.4 * len(perts)), 3 * len(camp.scenarios)),
                                 squeeze=False)
        for ax, scen in zip(axes[:, 0], camp.scenarios):
            for j, label in enumerate(labels):
                data = [[r["metrics"].get(metric) for r in ok if r["run"]["scenario_label"] == scen
                         and r["run"]["perturbation"] == p and r["run"]["controller_label"] == label
                         and r["metrics"].get(metric) is not None] for p in perts]
                pos = [i + (j - (len(labels) - 1) / 2) * width for i in range(len(perts))]
                keep = [(x, d) for x, d in zip(pos, data) if d]
                if keep:
                    bp = ax.boxplot([d for _, d in keep], positions=[x for x, _ in keep], widths=width * 0.9,
                                    patch_artist=True, manage_ticks=False, medianprops={"color": "black"})
                    for box in bp["boxes"]:
                        box.set_facecolor(f"C{j}")
                ax.plot([], [], color=f"C{j}", lw=6, label=label)
            ax.set_xticks(range(len(perts)), perts, rotation=20, fontsize=8)
            ax.set_title(scen, fontsize=9)
            ax.set_ylabel(metric, fontsize=8)
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=8)
        fig.tight_layout()
        path = out_dir / f"box_{metric}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


# ---- driver -------------------------------------------------------------------------------------------
def _client(scheduler: str | None, workers: int):
    from dask.distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, worker_dashboard_address=None)
    return Client(cluster), cluster


def execute_on_dask(runs: list[dict], scheduler: str | None = None, workers: int = 2):
    """Execute run specs on dask (a LocalCluster of `workers` processes unless `scheduler` is the
    address of a running one); yield each record as its run finishes (completion order)."""
    client, cluster = _client(scheduler, workers)
    try:
        from dask.distributed import as_completed
        futures = client.map(execute_run, runs, key=[f"run-{r['key']}" for r in runs], pure=False)
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_campaign(camp: Campaign, out: Path, scheduler: str | None = None, workers: int = 2,
                 progress: bool = True) -> tuple[dict, int]:
    """Run the campaign's unfinished runs on dask, storing each at once; then summarise.
    Returns (summary, number of runs executed now)."""
    out = Path(out)
    runs_dir = out / "runs"
    runs = camp.runs()
    done = load_finished(runs_dir, runs)
    todo = [r for r in runs if r["key"] not in done]
    records = dict(done)
    started = time.perf_counter()
    if todo:
        with tqdm(total=len(runs), initial=len(done), desc=camp.name, unit="run", disable=not progress) as bar:
            for record in execute_on_dask(todo, scheduler, workers):
                store(record, runs_dir)
                records[record["run"]["key"]] = record
                bar.update(1)
    ordered = [records[r["key"]] for r in runs if r["key"] in records]
    summary = summarize(camp, ordered)
    header = {"runs executed now": len(todo), "runs resumed from disk": len(done),
              "wall time (s)": round(time.perf_counter() - started, 1),
              "seeds": list(camp.seeds), "duration (s)": camp.duration or "scenario stop rule",
              "workers": scheduler or f"LocalCluster, {workers} processes x 1 thread"}
    summary["header"] = header
    (out / "summary.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    text = summary_markdown(camp, summary, header)
    (out / "summary.md").write_text(text)
    plot_boxes(camp, ordered, out)
    return summary, len(todo)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="awoisv-campaign", description=__doc__.splitlines()[0])
    p.add_argument("spec", type=Path, nargs="?", default=None,
                   help=f"campaign YAML (default: the package's config/{DEFAULT_SPEC})")
    p.add_argument("--out", type=Path, default=None, help="output directory (default results/campaign/NAME)")
    p.add_argument("--scheduler", default=None, help="address of an existing dask scheduler (default: a "
                   "LocalCluster on this machine)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--quick", action="store_true", help="the spec's quick block (fewer seeds, shorter runs)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no printed summary")
    return p


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.workers < 1:
        parser.error(f"--workers: must be >= 1, got {args.workers}")
    try:
        camp = load_campaign(args.spec or config_file(DEFAULT_SPEC), args.quick)
    except ValueError as exc:
        parser.error(str(exc))
    out = args.out or Path("results") / "campaign" / camp.name
    out.mkdir(parents=True, exist_ok=True)
    summary, _ = run_campaign(camp, out, args.scheduler, args.workers, progress=not args.quiet)
    if not args.quiet:
        print((out / "summary.md").read_text())
        print(f"results in {out}")
    return 1 if summary["failed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
