"""`awoisv-sim`: one offline closed-loop run (controller against the truth plant) with its outputs.

Writes into --out: timeseries.csv (one row per control step), metrics.json and (unless --no-plots)
the figures of plots.plot_run (plots.RUN_FIGURES .png). Exit status 0 on success, 2 on
bad arguments or configuration files.
"""
from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..config_check import writable_dir
from ..control import CONTROLLER_NAMES, MpcConfig
from ..frenet import Scenario, available_scenarios, load_scenario
from ..metrics import SMOOTHNESS_WINDOW
from ..resources import describe
from ..sim import PlantConfig
from ..vehicle import VehicleParams
from .runner import ClosedLoopResult, simulate


@dataclass(frozen=True)
class RunSettings:
    """Configuration files (None: the package default, see resources.py) and plant overrides
    shared by every run of one invocation."""

    vehicle: Path | None = None
    mpc_config: Path | None = None
    plant_config: Path | None = None
    noise: bool = True
    seed: int | None = None

    def load(self) -> tuple[VehicleParams, MpcConfig, PlantConfig]:
        """Parse the files (ValueError naming the file or field on bad content)."""
        vehicle = VehicleParams.from_yaml(self.vehicle)
        mpc = MpcConfig.from_yaml(self.mpc_config)
        plant = PlantConfig.from_yaml(self.plant_config)
        changes = {} if self.noise else {"measurement_noise": False}
        if self.seed is not None:
            changes["seed"] = self.seed
        return vehicle, mpc, plant.with_changes(**changes) if changes else plant


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def non_negative_int(text: str) -> int:
    """argparse type: an integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def check_duration(parser: argparse.ArgumentParser, duration: float | None, mpc: MpcConfig) -> None:
    """--duration must cover the SMOOTHNESS_WINDOW control steps the run's metrics need."""
    shortest = SMOOTHNESS_WINDOW * mpc.control_period
    if duration is not None and duration < shortest:
        parser.error(f"--duration: must be >= {shortest:g} s ({SMOOTHNESS_WINDOW} control steps for the "
                     f"smoothness metric), got {duration:g}")


def add_settings_arguments(parser: argparse.ArgumentParser) -> None:
    """--vehicle, --mpc-config, --plant-config, --no-noise, --seed."""
    parser.add_argument("--vehicle", type=Path, default=None,
                        help=f"vehicle YAML (default: {describe('config/vehicle_4axle.yaml')})")
    parser.add_argument("--mpc-config", type=Path, default=None,
                        help=f"controller YAML (default: {describe('config/mpc.yaml')})")
    parser.add_argument("--plant-config", type=Path, default=None,
                        help=f"truth-plant YAML (default: {describe('config/plant.yaml')})")
    parser.add_argument("--no-noise", action="store_true", help="switch the plant's measurement noise off")
    parser.add_argument("--seed", type=non_negative_int, default=None, help="measurement-noise seed")


def settings_from_args(args) -> RunSettings:
    return RunSettings(args.vehicle, args.mpc_config, args.plant_config, not args.no_noise, args.seed)


def run_and_write(scenario: Scenario, controller: str, settings: RunSettings, out_dir: Path,
                  duration: float | None = None, progress: bool | None = False, plots: bool = True) -> ClosedLoopResult:
    """Simulate one run and write timeseries.csv, metrics.json and (plots=True) the run figures
    into out_dir (progress as in runner.simulate)."""
    vehicle, mpc, plant = settings.load()
    out_dir = writable_dir(out_dir)   # before the run: an unwritable --out must not lose its results
    result = simulate(scenario, controller, vehicle=vehicle, mpc_config=mpc, plant_config=plant,
                      duration=duration, progress=progress)
    result.to_csv(out_dir / "timeseries.csv")
    (out_dir / "metrics.json").write_text(json.dumps(result.metrics, indent=2, allow_nan=False) + "\n")
    if plots:
        from . import plots as figures  # matplotlib only where figures are drawn

        figures.plot_run(result, scenario.path, out_dir, mpc.control_period)
    return result


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="awoisv-sim", description=__doc__.splitlines()[0])
    p.add_argument("--scenario", required=True,
                   help="scenario name (config/scenarios: case1, case2, case3) or YAML file")
    p.add_argument("--speed", type=positive_float, default=None,
                   help="peak target speed in m/s (default: the scenario's)")
    p.add_argument("--controller", default="ft-ltvmpc", help=f"one of {', '.join(CONTROLLER_NAMES)}")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--duration", type=positive_float, default=None,
                   help="stop after this many seconds (default: the scenario's stop rule)")
    add_settings_arguments(p)
    p.add_argument("--no-plots", action="store_true", help="write the CSV and metrics only, no figures")
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar, no summary (the bar, on stderr, is shown only on a terminal)")
    return p


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.controller not in CONTROLLER_NAMES:
        parser.error(f"unknown controller {args.controller!r}; choose one of {', '.join(CONTROLLER_NAMES)}")
    settings = settings_from_args(args)
    try:
        scenario = load_scenario(args.scenario, speed=args.speed)
        _, mpc, _ = settings.load()
    except ValueError as exc:
        parser.error(str(exc) if "unknown scenario" not in str(exc)
                     else f"unknown scenario {args.scenario!r}; available: {', '.join(available_scenarios())}")
    check_duration(parser, args.duration, mpc)
    try:
        writable_dir(args.out)
    except ValueError as exc:
        parser.error(str(exc))
    result = run_and_write(scenario, args.controller, settings, args.out, args.duration,
                           progress=False if args.quiet else None, plots=not args.no_plots)
    if not args.quiet:
        m = result.metrics
        print(f"{scenario.name} @ {scenario.speed:g} m/s, {args.controller}: {m['duration_s']:.1f} s, "
              f"|d| max {m['lateral_error_max_m']:.3f} m, heading max {m['heading_error_max_deg']:.2f} deg, "
              f"solve median {m['solve_time_median_ms']:.2f} ms, step median {m['step_time_median_ms']:.2f} ms, "
              f"{m['solver_failures']} solver failures -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
