# Does the default controllers' standing hold off the paper's three cases? Three paths of our own
# (docs/campaigns/paths/: crabbed lane changes at 6 m/s, a tight diagonal S-curve at 3 m/s, a
# 10 m/s arc with a heading change) x seeds 0-4 x 4 plants, LTVMPC and FT-LTVMPC at the defaults
# and with Table 3's input weight on beta_R - beta_ff (r_feedforward_diag [19.1, 19.1], the
# defaults before 24 Dec), each paired with its own LTVMPC. Run from the repository root (the
# scenario files are relative paths):
# awoisv-campaign docs/campaigns/other_paths.yaml --out results/campaign/other_paths
campaign:
  name: other_paths
  baseline: ltvmpc
  controllers:
    ltvmpc: {controller: ltvmpc}
    ft-ltvmpc: {controller: ft-ltvmpc}
    ltvmpc_table3: {controller: ltvmpc, mpc: {r_feedforward_diag: [19.1, 19.1]}}
    ft_table3: {controller: ft-ltvmpc, mpc: {r_feedforward_diag: [19.1, 19.1]}}
  scenarios:
    lane_change_crab: {scenario: docs/campaigns/paths/lane_change_crab.yaml}
    diagonal_s_3mps: {scenario: docs/campaigns/paths/diagonal_s_3mps.yaml}
    arc_10mps: {scenario: docs/campaigns/paths/arc_10mps.yaml}
  seeds: {first: 0, count: 5}
  duration: null
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
    steer_lag_0.15: {steer_time_constant: 0.15}
    combined: {cornering_stiffness: 0.7, steer_time_constant: 0.15, transport_delay_steps: 2,
               mass: 1.2, yaw_inertia: 1.2, noise_scale: 1.5}
  metrics: [lateral_error_median_m, lateral_error_max_m, heading_error_median_deg,
            heading_error_max_deg, heading_lag_s, input_smoothness_sigma_avg, solver_failures]
  comparisons:
    - {metric: lateral_error_median_m, tolerance: 0.0}
    - {metric: heading_error_median_deg, tolerance: 0.0}
    - {metric: lateral_error_max_m, tolerance: 0.10}
    - {metric: input_smoothness_sigma_avg, tolerance: 0.0}
