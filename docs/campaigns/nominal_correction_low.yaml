# T_c below 0.1 s, on the sweep's set (docs/results.md, "Nominal correction"; seeds 0-3, where
# T_c = 0.1 s was chosen): does a shorter correction keep gaining on tracking, and what does it cost
# in smoothness?
# awoisv-campaign docs/campaigns/nominal_correction_low.yaml --out results/campaign/tc_low
campaign:
  name: tc_low
  baseline: ltvmpc
  controllers:
    ltvmpc: {controller: ltvmpc}
    ft-tc0.1: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.1}}
    ft-tc0.05: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.05}}
    ft-tc0.03: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.03}}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case3: {scenario: case3}
  seeds: [0, 1, 2, 3]
  duration: 20.0
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
