"""The one state and input index layout of the controllers, their QP and the mpc_solver node.

State x (NX = 5), Frenet frame of the reference path (SPEC.md): s arc length (m), d lateral
offset (m, > 0 left of the path), e_psi = psi - psi_path (rad), beta body sideslip (rad),
r yaw rate (rad/s). Input u (NU = 2): theta_R, beta_R, the ICR angles (rad).
"""
from __future__ import annotations

S, D, E_PSI, BETA, R = range(5)
NX = 5
STATE_NAMES = ("s", "d", "e_psi", "beta", "r")
THETA_R, BETA_R = range(2)
NU = 2
INPUT_NAMES = ("theta_R", "beta_R")
