"""T-LTVMPC and FT-LTVMPC (paper Sec. 4.3): nominal LTVMPC plus error feedback
u = u_bar + K_e e_hat + K_i z.

The nominal state x_bar starts at the measurement and then follows the nominal model with the
nominal input (control-period ZOH). e = x - x_bar is fed back raw (T-LTVMPC) or through the Kalman
filter with hysteresis (FT-LTVMPC; its prediction uses the transition and the integral input of
the step that just ended). z is the leaky integral of the raw d and e_psi tube errors
(while |v| >= INTEGRATION_MIN_SPEED; anti-windup: |K_i z| <= integral_limit per input), used
where feedback_integral_weight is non-zero (tube.py); it is kept across re-centring, since the
model mismatch it compensates persists. The nominal problem's constraints are tightened by the RPI box
E (beta band, r, input box, LoSM bound). The s component is re-centred every step (no input acts
on it); the whole nominal state is re-centred on the measurement when some |e_i| exceeds
`tube_reset_factor` times (tube half-width + measurement noise bound M_e): a large disturbance or
the start of a run; the filter is reset with it. The model is linearised about the nominal input.
With `nominal_correction_time` T_c > 0 the nominal state is also pulled towards the measurement
every step, x_bar += (T / T_c) e on (d, e_psi, beta, r) (a low-pass of the measurement: the noise
is averaged over about T_c, while a mismatch the slow tube feedback cannot absorb no longer lets
x_bar drift from the plant); the filter's transition includes the correction.
"""
from __future__ import annotations

import numpy as np

from ..resources import tube_table_file
from ..vehicle import VehicleParams
from .config import MpcConfig
from .contracts import ErrorEstimator
from .error_filter import FilteredError, IdentityEstimator
from .layout import NX
from .ltvmpc import LtvMpc
from .prediction_model import FrenetModel
from .tube import INTEGRATED, NE, TubeTable, Z, gain_fingerprint, integrator_decay, synthesize

DEFAULT_DISTURBANCE = (0.002, 0.001, 0.002, 0.002)  # per control step on (d, e_psi, beta, r), see tube.py
INTEGRATION_MIN_SPEED = 0.5  # m/s, below it the lateral errors are not integrated (no lateral authority)
_UNIT_BETA = np.eye(NE)[3]   # picks beta out of the tube error
_Z_COLUMNS = slice(Z[0], Z[-1] + 1)                          # Z and INTEGRATED as slices (contiguous):
_INTEGRATED_ROWS = slice(INTEGRATED[0], INTEGRATED[-1] + 1)  # views instead of per-step copies


def load_tube_table(vehicle: VehicleParams, cfg: MpcConfig) -> TubeTable:
    """The shipped table (data/tube_table.json, see resources.py) when it was made for this gain
    configuration; otherwise one synthesised now for the stored (or default) disturbance."""
    disturbance = DEFAULT_DISTURBANCE
    stored = tube_table_file()
    if stored is not None:
        table = TubeTable.load(stored)
        if table.fingerprint == gain_fingerprint(cfg, vehicle):
            return table
        disturbance = table.disturbance[1:]
    return synthesize(vehicle, cfg, disturbance)


class TubeLtvMpc(LtvMpc):
    """T-LTVMPC: feedback on the raw tube error (IdentityEstimator); FT-LTVMPC passes another
    ErrorEstimator. The estimator is reset whenever the tube is re-centred. x_bar and u_bar hold
    the next step's nominal state and input once prepare() (or the next step) has run."""

    name = "t-ltvmpc"
    auto_point = "predicted"   # the nominal state: known one step ahead

    def __init__(self, vehicle: VehicleParams, config: MpcConfig | None = None,
                 model: FrenetModel | None = None, tube: TubeTable | None = None,
                 estimator: ErrorEstimator | None = None) -> None:
        self.estimator = estimator or IdentityEstimator()
        super().__init__(vehicle, config, model)
        self.tube = tube or load_tube_table(vehicle, self.cfg)
        self._decay = integrator_decay(self.cfg.control_period, self.cfg.integral_leak_time)
        self._noise_bound = np.asarray(self.cfg.noise_bound)[1:]   # (d, e_psi, beta, r)
        self._theta_margin_cap = self.cfg.max_tightening * np.arctan(1.0 / self._losm_h)   # rad
        lam = self.cfg.control_period / self.cfg.nominal_correction_time if self.cfg.nominal_correction_time else 0.0
        self._correction = np.array([0.0, lam, lam, lam, lam])   # s is re-centred anyway
        self._keep = np.diag(1.0 - self._correction)             # the error left after the correction
        self.resets = 0

    def reset(self) -> None:
        super().reset()
        self.x_bar: np.ndarray | None = None
        self.u_bar = np.zeros(2)
        self._e = np.zeros(NX)
        self._e_fb = np.zeros(NX)
        self.z = np.zeros(2)
        self._half_widths = np.zeros(NE)
        self._a_e = np.eye(NX)          # error transition of the step that ends now (filter prediction)
        self._drive = np.zeros(NX)      # effect of the integral input applied in the previous step
        self.gain = np.zeros((2, NE))

    def _initial_state(self, x_meas: np.ndarray) -> np.ndarray:
        h, self.gain = self.tube.at(self._speed)
        self._half_widths = h
        if self.x_bar is not None:
            self.x_bar[0] = x_meas[0]
            e = x_meas - self.x_bar
            allowed = self.cfg.tube_reset_factor * (h[1:5] + self._noise_bound)
            if (np.abs(e[1:]) > allowed).any():
                self.x_bar = None
        if self.x_bar is None:
            self.x_bar = x_meas.copy()
            self.resets += 1
            self.estimator.reset()
            self._drive = np.zeros(NX)
            self.estimator.predict(self._a_e, self._drive)
        elif self._correction.any():
            self.x_bar += self._correction * (x_meas - self.x_bar)
        self._e = x_meas - self.x_bar
        return self.x_bar.copy()

    def _feedback(self, x_meas: np.ndarray) -> np.ndarray:
        self._e_fb = self.estimator.correct(self._e)   # predicted when the previous step ended
        k_i = self.gain[:, _Z_COLUMNS]
        if abs(self._speed) >= INTEGRATION_MIN_SPEED and k_i.any():
            self.z = self._decay * self.z + self.cfg.control_period * self._e[_INTEGRATED_ROWS]
            u_i = np.abs(k_i @ self.z).max()
            if u_i > self.cfg.integral_limit:
                self.z *= self.cfg.integral_limit / u_i
        return self.gain @ np.concatenate([self._e_fb, self.z])

    def _tightening(self, losm_b: float) -> dict:
        """Pontryagin difference with the box E (and K E for inputs), each margin capped at
        `max_tightening` of its bound so the nominal problem keeps room (the soft constraints and
        the tube re-centring cover the rest)."""
        h, k, cfg = self._half_widths, self.gain, self.cfg
        cap = cfg.max_tightening
        beta_row = np.abs(_UNIT_BETA - k[1]) @ h
        u_margin = np.minimum(np.abs(k) @ h, cap * cfg.input_limit)
        theta = np.abs(k[0]) @ h + abs(losm_b) * (np.abs(k[1]) @ h)
        return dict(beta=float(min(beta_row, cap * cfg.beta_band)), r=float(min(h[4], cap * cfg.r_max)),
                    u=u_margin, theta=float(min(theta, self._theta_margin_cap)))

    def _previous_input(self) -> np.ndarray:
        """The nominal input: linearising about the applied one would feed the error noise into
        the model and the steering-rate rows."""
        return self.u_bar

    def _after_command(self, x_next: np.ndarray, u_nominal: np.ndarray, ad_c: np.ndarray, bd_c: np.ndarray) -> None:
        """The next nominal state and input; the error transition of the step that starts now and
        the integral input's effect on the next error, into the estimator's prediction."""
        self.u_bar = np.asarray(u_nominal, dtype=float).copy()
        self.x_bar = x_next
        self._a_e = self._keep @ (ad_c + bd_c @ self.gain[:, :5])
        self._drive = self._keep @ (bd_c @ (self.gain[:, _Z_COLUMNS] @ self.z))
        self.estimator.predict(self._a_e, self._drive)

    def _tube_info(self) -> tuple[np.ndarray, np.ndarray]:
        return self._e.copy(), self._e_fb.copy()


class FilteredTubeLtvMpc(TubeLtvMpc):
    """FT-LTVMPC: the error goes through FilteredError before the feedback."""

    name = "ft-ltvmpc"

    def __init__(self, vehicle: VehicleParams, config: MpcConfig | None = None,
                 model: FrenetModel | None = None, tube: TubeTable | None = None) -> None:
        cfg = config or MpcConfig()
        super().__init__(vehicle, cfg, model, tube, FilteredError(
            cfg.kalman_process_var, cfg.kalman_measurement_var, cfg.hysteresis))
