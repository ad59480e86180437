# Case 3 of the paper (Sec. 5.4, HIL): composite path combining LoSM, LoSDM and DSDM sections,
# forward speed 0 -> 8 m/s -> 0. Geometry rationale and measured figures: docs/scenarios.md.
# Units: m, m/s, m/s^2, 1/m, deg (keys *_deg). Every segment carries its intended motion mode.
name: case3
description: >
  Start at standstill on a straight (LoSDM), ramp the reference relative heading to +20 deg and
  crab diagonally (DSDM), straighten, take a 22 m left turn at up to 6 m/s while turning the body
  to -20 deg relative to the path (LoSM, clothoid entry and exit), crab at -20 deg (DSDM), take a
  40 m right turn at 8 m/s with the body turning to +15 deg (LoSM), straighten and stop at the end
  (LoSDM). Curvature changes through clothoids and e_psi_ref through cosine ramps, so the
  reference wheel angles are continuous.
speed: 8.0                       # m/s target where a segment gives no v_ref
speed_profile: {v_start: 0.0, v_end: 0.0, a_accel: 0.5, a_decel: 0.5, v_creep: 0.3}
controllers: [LTVMPC, T-LTVMPC, FT-LTVMPC]
ds: 0.05
start: {x: 0.0, y: 0.0, heading_deg: 0.0}
initial: {s: 0.0, d: 0.0, e_psi_deg: 0.0}   # v: the reference speed at s = 0, i.e. standstill
stop: {at: end_of_path, time_factor: 1.5}
segments:
  - {type: straight, length: 40.0, mode: LoSDM, name: start straight}
  - type: straight
    length: 30.0
    mode: LoSM
    name: crab-in ramp
    e_psi_ref_deg: {from: 0.0, to: 20.0, shape: cosine}
  - {type: straight, length: 60.0, mode: DSDM, name: diagonal +20 deg, e_psi_ref_deg: 20.0}
  - type: straight
    length: 30.0
    mode: LoSM
    name: crab-out ramp
    e_psi_ref_deg: {from: 20.0, to: 0.0, shape: cosine}
  - {type: straight, length: 25.0, mode: LoSDM, name: straight before left turn}
  - {type: clothoid, length: 25.0, kappa_start: 0.0, kappa_end: 0.0454545454545, mode: LoSM,
     name: left turn entry, v_ref: 6.0}
  - type: arc
    radius: 22.0
    direction: left
    angle_deg: 60.0
    mode: LoSM
    name: left turn R 22 m
    v_ref: 6.0
    e_psi_ref_deg: {from: 0.0, to: -20.0, shape: cosine}
  - {type: clothoid, length: 25.0, kappa_start: 0.0454545454545, kappa_end: 0.0, mode: LoSM,
     name: left turn exit, v_ref: 6.0, e_psi_ref_deg: -20.0}
  - {type: straight, length: 50.0, mode: DSDM, name: diagonal -20 deg, e_psi_ref_deg: -20.0}
  - type: straight
    length: 30.0
    mode: LoSM
    name: crab-out ramp 2
    e_psi_ref_deg: {from: -20.0, to: 0.0, shape: cosine}
  - {type: clothoid, length: 20.0, kappa_start: 0.0, kappa_end: -0.025, mode: LoSM, name: right turn entry}
  - type: arc
    radius: 40.0
    direction: right
    angle_deg: 60.0
    mode: LoSM
    name: right turn R 40 m
    e_psi_ref_deg: {from: 0.0, to: 15.0, shape: cosine}
  - {type: clothoid, length: 20.0, kappa_start: -0.025, kappa_end: 0.0, mode: LoSM, name: right turn exit,
     e_psi_ref_deg: 15.0}
  - type: straight
    length: 30.0
    mode: LoSM
    name: crab-out ramp 3
    e_psi_ref_deg: {from: 15.0, to: 0.0, shape: cosine}
  - {type: straight, length: 70.0, mode: LoSDM, name: stopping straight}
