# The tube family at the default T_c = 0.1 s on seeds not used so far (8-11): is FT-LTVMPC still the
# smoothest when T-LTVMPC gets the same nominal correction, and do the out-of-sample win rates of
# docs/results.md ("Nominal correction") repeat?
# awoisv-campaign docs/campaigns/tube_family_seeds_8_11.yaml --out results/campaign/tube_family
campaign:
  name: tube_family
  baseline: ltvmpc
  controllers:
    ltvmpc: {controller: ltvmpc}
    t-ltvmpc: {controller: t-ltvmpc}
    ft-ltvmpc: {controller: ft-ltvmpc}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case2: {scenario: case2}
    case3: {scenario: case3}
  seeds: [8, 9, 10, 11]
  duration: 20.0
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
    steer_lag_0.15: {steer_time_constant: 0.15}
    delay_2: {transport_delay_steps: 2}
