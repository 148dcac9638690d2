"""The few human lines of a run summary that simulate, summarize and launch print."""


_REASON_TEXT = {'not_recorded': 'no termination recorded, last state'}   # bag.summary's


def format_summary(summary: dict) -> str:
    """Return a few human lines of the summary."""
    term = summary['termination']
    lines = [
        f"scenario {summary['scenario']} ({summary['configuration']}): "
        f"{_REASON_TEXT.get(term['reason'], term['reason'])} at "
        f"t = {term['t_s']:.1f} s ({term['t_s'] / 86400.0:.2f} d), "
        f"l1 = {term['l1_m'] / 1e3:.3f} km, l2 = {term['l2_m'] / 1e3:.3f} km",
        f"  theta1 [{summary['theta1_rad']['min']:+.4f}, {summary['theta1_rad']['max']:+.4f}] "
        f"rad, theta2 [{summary['theta2_rad']['min']:+.4f}, {summary['theta2_rad']['max']:+.4f}]"
        ' rad',
        f"  T1 [{summary['tension1_N']['min']:.4f}, {summary['tension1_N']['max']:.4f}] N, "
        f"T2 [{summary['tension2_N']['min']:.4f}, {summary['tension2_N']['max']:.4f}] N, "
        f"slack events {summary['slack_events']}",
        f"  L1 lies {summary['l1_point_above_anchor_m']:.1f} m above the anchor",
    ]
    if summary['adiabatic']:
        a = summary['adiabatic']
        lines.append(f'  theta2 envelope vs A(l) (eq. 71): largest relative difference '
                     f"{a['max_relative_difference']:.3g}, median "
                     f"{a['median_relative_difference']:.3g} over {a['cycles']} half-cycles")
    if summary['probe']:
        p = summary['probe']
        line = (f"  probe: {p['outcome']} after {p['time_of_flight_s']:.0f} s, periapsis "
                f"altitude {p['periapsis_altitude_km']:.1f} km")
        if 'shortest_release_to_surface_km' in p:
            line += (f"; shortest release to the surface {p['shortest_release_to_surface_km']:.1f}"
                     f' km, to the entry interface '
                     f"{p['shortest_release_to_entry_interface_km']:.1f} km")
        lines.append(line)
        lines += descent_lines(p)
    control = summary.get('reel_control')
    if control:
        arrival = ('not reached' if control['arrival_s'] is None
                   else f"at {control['arrival_s']:.0f} s ({control['arrival_s'] / 86400:.2f} d)")
        lines.append(f"  reel law {control['law']}: target {arrival}, largest |theta| of the "
                     f"reeled segment {control['max_abs_theta_rad']:.4f} rad, final swing "
                     f"amplitude {control['final_amplitude_rad']:.3g} rad")
    solver = summary['solver']
    wall = '' if solver['wall_s'] is None else f", {solver['wall_s']:.2f} s wall"   # None: a bag's
    lines.append(f"  solver {solver['method']} rtol {solver['rtol']:g}: {solver['rhs_evals']} "
                 f'right-hand-side evaluations{wall}')
    return '\n'.join(lines)


def descent_lines(p: dict) -> list[str]:
    """Return the probe's entry, peak loads and landing point as lines (those that happened)."""
    lines = []
    if p.get('entry'):
        e = p['entry']
        lines.append(f"  entry at {e['t_s']:.0f} s: {e['speed_mps']:.0f} m/s relative to the "
                     f"air, flight-path angle {e['flight_path_angle_deg']:.2f} deg, longitude "
                     f"{e['longitude_deg']:.2f} deg")
    if p.get('peak_deceleration_mps2') is not None:
        lines.append(f"  peak deceleration {p['peak_deceleration_mps2']:.1f} m/s^2 "
                     f"({p['peak_deceleration_g']:.2f} g) at "
                     f"{p['peak_deceleration_altitude_km']:.1f} km, peak heat flux "
                     f"{p['peak_heat_flux_W_per_m2'] / 1e4:.1f} W/cm^2, heat load "
                     f"{p['heat_load_J_per_m2'] / 1e4:.0f} J/cm^2")
    if p.get('impact'):
        i = p['impact']
        lines.append(f"  landing at {i['t_s']:.0f} s, {i['speed_mps']:.0f} m/s, longitude "
                     f"{i['longitude_deg']:.2f} deg, {i['downrange_km']:.0f} km downrange")
    return lines
