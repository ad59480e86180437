# Out-of-sample path for docs/campaigns/other_paths.yaml (not one of the paper's cases): two lane
# changes of a sinusoidal-curvature S (|R| >= 45 m) at 6 m/s, the body crabbing at +15 deg through
# the first and -15 deg through the second. Units: m, m/s, deg (keys *_deg).
name: lane_change_crab
description: Two crabbed lane changes at 6 m/s.
speed: 6.0
ds: 0.05
start: {x: 0.0, y: 0.0, heading_deg: 0.0}
initial: {s: 0.0, d: 0.0, e_psi_deg: 0.0}
stop: {at: end_of_path, time_factor: 1.5}
segments:
  - {type: straight, length: 20.0, mode: LoSDM, name: lead-in}
  - {type: straight, length: 20.0, mode: LoSM, name: crab ramp in, e_psi_ref_deg: {from: 0.0, to: 15.0, shape: cosine}}
  - {type: sinusoidal_curvature, length: 50.0, periods: 1, radius_min: 45.0, phase_deg: 0.0, mode: LoSM,
     name: lane change 1, e_psi_ref_deg: 15.0}
  - {type: straight, length: 30.0, mode: LoSM, name: crab swap, e_psi_ref_deg: {from: 15.0, to: -15.0, shape: cosine}}
  - {type: sinusoidal_curvature, length: 50.0, periods: 1, radius_min: 45.0, phase_deg: 180.0, mode: LoSM,
     name: lane change 2, e_psi_ref_deg: -15.0}
  - {type: straight, length: 20.0, mode: LoSM, name: crab ramp out, e_psi_ref_deg: {from: -15.0, to: 0.0, shape: cosine}}
  - {type: straight, length: 20.0, mode: LoSDM, name: lead-out}
