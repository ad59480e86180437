# Out-of-sample path for docs/campaigns/other_paths.yaml: a 90 deg left arc of R 60 m at 10 m/s
# (clothoid entry and exit), the body turning to +10 deg relative heading in the arc. Units: m,
# m/s, 1/m, deg.
name: arc_10mps
description: 10 m/s arc with a heading change.
speed: 10.0
ds: 0.05
start: {x: 0.0, y: 0.0, heading_deg: 0.0}
initial: {s: 0.0, d: 0.0, e_psi_deg: 0.0}
stop: {at: end_of_path, time_factor: 1.5}
segments:
  - {type: straight, length: 40.0, mode: LoSDM, name: lead-in}
  - {type: clothoid, length: 30.0, kappa_start: 0.0, kappa_end: 0.0166666666667, mode: LoSM, name: entry}
  - {type: arc, radius: 60.0, direction: left, angle_deg: 90.0, mode: LoSM, name: arc R 60 m,
     e_psi_ref_deg: {from: 0.0, to: 10.0, shape: cosine}}
  - {type: clothoid, length: 30.0, kappa_start: 0.0166666666667, kappa_end: 0.0, mode: LoSM, name: exit,
     e_psi_ref_deg: {from: 10.0, to: 0.0, shape: cosine}}
  - {type: straight, length: 40.0, mode: LoSDM, name: lead-out}
