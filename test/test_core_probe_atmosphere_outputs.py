"""`simulate probe-landing`: summary.json's entry, loads and landing, and probe_trajectory.csv.

A fast reel (10 m/s) reaches the release in ~1.7 d of sim time; the rest release (eq. 36) flies
the same whatever the instant.
"""

import json

import numpy as np
from phobos_elevator_ros import cli

FAST = ('--set', 'reel_speed_mps=10.0', '--set', 'ramp_time_s=5000.0',
        '--set', 'telemetry_rate_hz=1e-4', '--set', 'control_rate_hz=1e-4')


def test_simulate_probe_landing_reports_entry_loads_and_landing(tmp_path, capsys):
    out = tmp_path / 'landing'
    assert cli.main(['simulate', 'probe-landing', *FAST, '--out', str(out)]) == 0
    printed = capsys.readouterr().out
    assert 'entry at' in printed and 'peak deceleration' in printed and 'landing at' in printed
    probe = json.loads((out / 'summary.json').read_text())['probe']
    assert probe['outcome'] == 'mars_impact'
    entry, impact = probe['entry'], probe['impact']
    assert entry['t_s'] == probe['entry_interface_time_s'] < impact['t_s'] == \
        probe['time_of_flight_s']
    assert 3.5e3 < entry['speed_mps'] < 4.2e3 and -10.0 < entry['flight_path_angle_deg'] < 0.0
    assert impact['speed_mps'] > impact['terminal_speed_mps']        # the lag of the descent
    assert impact['downrange_km'] > entry['downrange_km'] > 0.0
    assert -180.0 <= impact['longitude_deg'] <= 180.0
    assert probe['peak_deceleration_g'] * 9.80665 == probe['peak_deceleration_mps2'] > 0.0
    assert 0.0 < probe['peak_deceleration_altitude_km'] < 60.0
    # the surface root with the air, between the vacuum roots (to the entry interface and to
    # the surface, 1441.9 km), is the scenario's release length
    assert 1384.0 < probe['shortest_release_to_surface_km'] < 1441.0
    flight = np.genfromtxt(out / 'probe_trajectory.csv', delimiter=',', names=True)
    assert abs(flight['altitude_m'][-1]) < 1.0
    air = flight['t_s'] >= entry['t_s']
    assert flight['heat_flux_W_per_m2'][~air].max() == 0.0
    # the samples' largest heat flux and their heat load, against the Gauss nodes' (steps)
    assert abs(flight['heat_flux_W_per_m2'].max() / probe['peak_heat_flux_W_per_m2'] - 1) < 1e-3
    load = np.trapezoid(flight['heat_flux_W_per_m2'][air], flight['t_s'][air])
    assert abs(load / probe['heat_load_J_per_m2'] - 1.0) < 0.01
    dynamic = flight['dynamic_pressure_Pa']
    assert dynamic.max() == np.max(dynamic[air]) > 0.0
    assert (out / 'probe.png').read_bytes()[:4] == b'\x89PNG'
