# 4-axle AWOISV of the paper's Table 2 (plus actuator and wheel data the paper does not give).
# Body frame: origin at the CG, x forward, y left. Units in comments.
vehicle:
  mass: 10000.0                  # kg
  yaw_inertia: 34823.0           # kg m^2, about the CG
  axle_x: [3.55, 1.75, -1.75, -3.55]   # m, axle positions front to rear (any N >= 2, descending)
  track: 2.72                    # m, wheel track M (left wheel at +M/2, right at -M/2)
  cg_height: 1.21                # m
  cornering_stiffness: 40000.0   # N/rad, per tire
  friction_coefficient: 0.85     # -, tire-road mu
  wheel_radius: 0.35             # m, effective rolling radius R_eff
  wheel_inertia: 12.0            # kg m^2, per wheel spin inertia (not in the paper; assumed)
  steer_max: 1.5707963267948966  # rad, |delta| limit (pi/2)
  steer_rate_max: 1.5707963267948966  # rad/s, wheel steering rate limit (90 deg/s)
  steer_time_constant: 0.05      # s, first-order steering actuator lag (not in the paper; assumed)
  max_wheel_torque: 6000.0       # N m, per-wheel drive/brake torque limit (assumed)
