# Classical elevator, climber descent from the station to Phobos (paper section 4.2, Fig. 4).
# ROS 2 parameters file: the `/**` block is the scenario, read by the core and every node.
/**:
  ros__parameters:
    scenario: classical-descent
    configuration: classical
    m1_kg: 10.0             # climber
    m2_kg: 100.0            # station at the end of the tether
    total_length_m: 100000.0
    reel_start_m: 99990.0   # L - l0
    reel_target_m: 10.0     # l0: the paper leaves it open
    reel_speed_mps: 0.5     # the paper writes V = -0.5 m/s: the direction follows from start and target
    ramp_time_s: 25.0
    theta1_rad: 0.1
    theta2_rad: -0.1
    theta1_rate_radps: 0.0
    theta2_rate_radps: 0.0
    initial_true_anomaly_rad: 0.0   # Phobos at periapsis at t = 0 (the paper does not say)
    telemetry_rate_hz: 0.016666666666666666   # a sample a minute of sim time
    control_rate_hz: 0.016666666666666666     # a reel command a minute
