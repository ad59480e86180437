# Case 1 of the paper (Sec. 5.2): sinusoidal path, FT-LTVMPC at 2, 4, 6 and 8 m/s.
# Geometry rationale and measured figures: docs/scenarios.md. Units: m, m/s, deg (keys *_deg).
name: case1
description: >
  Straight lead-in, then three wavelengths of sinusoidal curvature (|R| >= 22 m) while the
  reference relative heading follows 30 deg cos(2 pi s / wavelength), then a straight lead-out.
  e_psi_ref is a quarter period out of phase with the curvature and turns the body against the
  path, so the reference yaw rate is a third of v kappa and stays below 0.3 rad/s at 8 m/s.
speed: 8.0                       # m/s constant target; callers override it (load_scenario(speed=...))
speed_sweep: [2.0, 4.0, 6.0, 8.0]
controllers: [FT-LTVMPC]
ds: 0.05
start: {x: 0.0, y: 0.0, heading_deg: 0.0}
initial: {s: 0.0, d: 0.0, e_psi_deg: 0.0}   # v: the target speed
stop: {at: end_of_path, time_factor: 1.5}
segments:
  - {type: straight, length: 20.0, mode: LoSDM, name: lead-in}
  - type: straight
    length: 30.0
    mode: LoSM
    name: heading ramp in
    e_psi_ref_deg: {from: 0.0, to: 30.0, shape: cosine}
  - type: sinusoidal_curvature
    length: 324.0                # 3 x 108 m
    periods: 3
    radius_min: 22.0             # kappa = sin(2 pi s / 108 m) / 22 m
    phase_deg: 0.0
    mode: LoSM
    name: sinusoidal section
    e_psi_ref_deg: {amplitude: 30.0, periods: 3, phase_deg: 90.0}
  - type: straight
    length: 30.0
    mode: LoSM
    name: heading ramp out
    e_psi_ref_deg: {from: 30.0, to: 0.0, shape: cosine}
  - {type: straight, length: 20.0, mode: LoSDM, name: lead-out}
