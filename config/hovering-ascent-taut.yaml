# Hovering elevator, end-mass deployed to 1500 km without going slack (libration_damping).
# Issue 13, paper section 5.3's deployment: the libration_damping law accelerates outwards
# at most pull_fraction of the net pull on the end-mass (2.25 mm/s^2 at 10 m), where the
# paper's ramp asks 3.93 mm/s^2, and damps the swing through the reel.
/**:
  ros__parameters:
    scenario: hovering-ascent-taut
    configuration: hovering
    m1_kg: 100.0
    m2_kg: 10.0
    l1_m: 10000.0
    reel_start_m: 10.0        # l0
    reel_target_m: 1500000.0
    reel_speed_mps: 0.5       # the paper's V
    ramp_time_s: 200.0
    hold_time_s: 86400.0      # a day at 1500 km after arrival, to see the swing left
    theta1_rad: 0.1
    theta2_rad: -0.1
    theta1_rate_radps: 0.0
    theta2_rate_radps: 0.0
    initial_true_anomaly_rad: 0.0
    telemetry_rate_hz: 0.0016666666666666668  # a sample and a reel command every 10 min
    control_rate_hz: 0.0016666666666666668
    on_slack: stop
    reel_law: libration_damping
    damping_gain: 2.0
    lean_angle_rad: 0.05
    reel_rate_per_s: 0.0002
    end_speed_mps: 0.01
    pull_fraction: 0.5        # outward acceleration <= half the net pull: T2 > 0
    max_duration_s: 3456000.0 # 40 days
