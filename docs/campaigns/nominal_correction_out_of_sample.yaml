# Out-of-sample check of T_c = 0.1 s on other seeds, cases and perturbations (docs/results.md):
# awoisv-campaign docs/campaigns/nominal_correction_out_of_sample.yaml --out results/campaign/tc_oos
campaign:
  name: tc_out_of_sample
  baseline: ltvmpc
  controllers:
    ltvmpc: {controller: ltvmpc}
    t-ltvmpc: {controller: t-ltvmpc, mpc: {nominal_correction_time: 0.0}}   # the paper's tube
    ft: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.0}}   # the paper's tube
    ft-tc0.1: {controller: ft-ltvmpc, mpc: {nominal_correction_time: 0.1}}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case2: {scenario: case2}
    case3: {scenario: case3}
  seeds: [4, 5, 6, 7]
  duration: 20.0
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
    steer_lag_0.15: {steer_time_constant: 0.15}
    delay_2: {transport_delay_steps: 2}
