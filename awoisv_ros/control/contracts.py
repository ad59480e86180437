"""The contracts between the parts of the controller core (typing.Protocol, checked at run time).

Frames and units follow control.layout: states x = (s, d, e_psi, beta, r) in the Frenet frame of
the reference path (m, m, rad, rad, rad/s), inputs u = (theta_R, beta_R) in rad, curvature kappa
in 1/m, speed v in m/s, times in s. Implementations: LtvMpc, TubeLtvMpc, FilteredTubeLtvMpc, Nmpc,
ConventionalMpc (Controller); FrenetModel, the C-MPC single-track model (PredictionModel); MpcQp
(QpBackend, OSQP); IdentityEstimator, FilteredError (ErrorEstimator).
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .types import Command, MeasuredState, Reference

if TYPE_CHECKING:
    from .qp import QpSolution


@runtime_checkable
class Controller(Protocol):
    """One step per control period: the measured state relative to the path and the reference
    over the horizon in, the theta_R-beta_R command (with its per-wheel angles, a SolveStatus and,
    for a safe stop or a refused input, the reason) out. Never raises on bad numbers: a refused
    input is a Command with status REJECTED_INPUT and safe_stop set."""

    name: str

    def reset(self) -> None:
        """Forget the previous plan and input (start of a run)."""

    def step(self, meas: MeasuredState, ref: Reference) -> Command:
        ...

    def prepare(self) -> None:
        """Work for the next step that needs no new measurement (LtvMpc: its linearisation), run
        once this step's command is sent; step() runs what was not prepared itself."""


@runtime_checkable
class PredictionModel(Protocol):
    """Continuous-time model dx/dt = f(x, u; kappa, v) and its linearisation (the controllers
    discretise it by exact zero-order hold, discretization.zoh)."""

    def f(self, x: ArrayLike, u: ArrayLike, kappa: float, v: float) -> np.ndarray:
        """dx/dt (NX,)."""

    def linearize(self, x0: ArrayLike, u0: ArrayLike, kappa: ArrayLike,
                  v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f0 (n, NX), A (n, NX, NX), B (n, NX, NU)) for each stage curvature in kappa (n,)."""

    def linearize_point(self, x0: ArrayLike, u0: ArrayLike, kappa: float,
                        v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f0 (NX,), A (NX, NX), B (NX, NU)) at one point."""

    def linearize_affine(self, x0: ArrayLike, u0: ArrayLike, kappa: float,
                         v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A (NX, NX), B (NX, NU), c = f0 - A x0 - B u0 (NX,), d(delta)/du at u0 (n_wheels, NU))
        at one point: the LTV controllers' per-step call (the last for the steering-rate rows)."""


@runtime_checkable
class QpBackend(Protocol):
    """The tracking QP of one controller: fixed sparsity built once, this step's numbers written
    by `update` (keywords: see MpcQp.update), solved by `solve` into a QpSolution (status, ok,
    iterations, solve time in s, predicted states (N+1, NX), inputs (N, NU), slack)."""

    def update(self, **numbers: np.ndarray | float) -> None:
        ...

    def solve(self) -> QpSolution:
        ...


@runtime_checkable
class ErrorEstimator(Protocol):
    """Tube error e = x_measured - x_nominal (NX,) in, the error the ancillary feedback acts on out.
    `predict` propagates the estimate over the step that starts now (`a_e` (NX, NX): its error
    transition; `drive` (NX,): the known effect of the integral input on e), run once the command
    is out, so it is also the place for the work of the next correction that needs no sample;
    `correct` takes the next sample in. `update` is the two in turn. Reset when the tube is
    re-centred (the step then predicts from the reset estimate)."""

    def reset(self) -> None:
        ...

    def predict(self, a_e: np.ndarray, drive: np.ndarray | None = None) -> None:
        ...

    def correct(self, e: np.ndarray) -> np.ndarray:
        ...

    def update(self, e: np.ndarray, a_e: np.ndarray, drive: np.ndarray | None = None) -> np.ndarray:
        ...
