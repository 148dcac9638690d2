# Hovering elevator, end-mass reeled back in to the station (paper section 5.4, Fig. 6).
# The swing grows as l2 shrinks; the run ends when segment 2 goes slack or |theta| reaches
# max_swing_rad, where the model (a taut rigid segment) stops holding.
/**:
  ros__parameters:
    scenario: hovering-descent
    configuration: hovering
    m1_kg: 100.0
    m2_kg: 10.0
    l1_m: 10000.0
    reel_start_m: 250000.0
    reel_target_m: 10.0     # l0
    reel_speed_mps: 0.5     # the paper writes V = -0.5 m/s
    ramp_time_s: 200.0
    theta1_rad: 0.1
    theta2_rad: -0.1
    theta1_rate_radps: 0.0
    theta2_rate_radps: 0.0
    initial_true_anomaly_rad: 0.0
    telemetry_rate_hz: 0.008333333333333333   # a sample every 2 min of sim time
    control_rate_hz: 0.008333333333333333
    on_slack: stop
