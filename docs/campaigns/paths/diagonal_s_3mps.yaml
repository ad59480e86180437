# Out-of-sample path for docs/campaigns/other_paths.yaml: a tight S-curve (|R| >= 12 m, two
# periods) driven diagonally (body at 25 deg to the path) at 3 m/s. Units: m, m/s, deg.
name: diagonal_s_3mps
description: Tight diagonal S-curve at 3 m/s.
speed: 3.0
ds: 0.05
start: {x: 0.0, y: 0.0, heading_deg: 0.0}
initial: {s: 0.0, d: 0.0, e_psi_deg: 0.0}
stop: {at: end_of_path, time_factor: 1.5}
segments:
  - {type: straight, length: 10.0, mode: LoSDM, name: lead-in}
  - {type: straight, length: 15.0, mode: LoSM, name: crab ramp in, e_psi_ref_deg: {from: 0.0, to: 25.0, shape: cosine}}
  - {type: sinusoidal_curvature, length: 80.0, periods: 2, radius_min: 12.0, phase_deg: 0.0, mode: LoSM,
     name: diagonal S, e_psi_ref_deg: 25.0}
  - {type: straight, length: 15.0, mode: LoSM, name: crab ramp out, e_psi_ref_deg: {from: 25.0, to: 0.0, shape: cosine}}
  - {type: straight, length: 10.0, mode: LoSDM, name: lead-out}
