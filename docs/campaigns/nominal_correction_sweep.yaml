# Sweep of the tube's nominal correction time T_c (docs/results.md, "Nominal correction"):
# awoisv-campaign docs/campaigns/nominal_correction_sweep.yaml --out results/campaign/tc_sweep
campaign:
  name: tc_sweep
  baseline: ltvmpc
  controllers:
    ltvmpc: {controller: ltvmpc}
    ft: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.0}}   # the paper's tube
    ft-tc1.0: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 1.0}}
    ft-tc0.3: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.3}}
    ft-tc0.1: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.1}}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case3: {scenario: case3}
  seeds: [0, 1, 2, 3]
  duration: 20.0
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
