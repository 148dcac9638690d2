"""Scenario parameters: the built-ins load, and bad values are refused naming the parameter."""

import math

from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.errors import ConfigurationError
import pytest

BUILTINS = ['classical-ascent', 'classical-ascent-shaped', 'classical-descent',
            'hovering-ascent', 'hovering-ascent-taut', 'hovering-descent',
            'hovering-retrieval-controlled', 'probe-landing', 'probe-release']


def test_every_builtin_loads_with_the_papers_parameters():
    assert scenario.builtin_names() == BUILTINS
    loaded = {name: scenario.load(name) for name in BUILTINS}
    ca = loaded['classical-ascent']
    assert (ca.m1_kg, ca.m2_kg, ca.total_length_m, ca.reel_speed_mps, ca.ramp_time_s) == \
        (10.0, 100.0, 100e3, 0.5, 25.0)
    assert (ca.theta1_rad, ca.theta2_rad) == (0.1, -0.1)
    assert loaded['classical-descent'].reel_target_m < loaded['classical-descent'].reel_start_m
    ha = loaded['hovering-ascent']
    assert (ha.configuration, ha.m1_kg, ha.m2_kg, ha.l1_m, ha.reel_target_m, ha.ramp_time_s) == \
        ('hovering', 100.0, 10.0, 10e3, 1.5e6, 200.0)
    assert loaded['hovering-descent'].reel_start_m == 250e3
    assert loaded['probe-release'].release_length_m == 1.5e6
    for name, sc in loaded.items():
        assert sc.scenario == name


@pytest.mark.parametrize('values, parameter', [
    ({'m1_kg': 0.0}, 'm1_kg'),
    ({'m2_kg': -5.0}, 'm2_kg'),
    ({'reel_speed_mps': 0.0}, 'reel_speed_mps'),
    ({'theta1_rad': math.nan}, 'theta1_rad'),
    ({'eccentricity': math.inf}, 'eccentricity'),
    ({'m1_kg': 'heavy'}, 'm1_kg'),
    ({'m1_kg': True}, 'm1_kg'),
    ({'configuration': 'orbital'}, 'configuration'),
    ({'no_such_parameter': 1.0}, 'no_such_parameter'),
    ({'ramp_time_s': 2e5}, 'ramp_time_s'),                       # ramps longer than the travel
    ({'reel_target_m': 100e3}, 'reel_target_m'),                 # classical: not below L
    ({'total_length_m': 3000.0, 'reel_target_m': 2000.0}, 'total_length_m'),   # below L1
    ({'configuration': 'hovering', 'l1_m': 3000.0}, 'l1_m'),                   # below L1
    ({'configuration': 'hovering', 'reel_target_m': 5.9e6}, 'reel_target_m'),  # past Mars
    ({'configuration': 'hovering', 'reel_target_m': 1e6, 'release_length_m': 2e6},
     'release_length_m'),
    ({'release_length_m': 5e4}, 'release_length_m'),             # classical has no probe
])
def test_bad_values_are_refused_naming_the_parameter(values, parameter):
    with pytest.raises(ConfigurationError) as info:
        scenario.from_parameters({'reel_start_m': 10.0, 'reel_target_m': 99990.0, **values})
    assert info.value.parameter == parameter
    assert str(info.value).startswith(parameter)
    assert '\n' not in str(info.value)


def test_files_and_overrides(tmp_path):
    good = tmp_path / 'mine.yaml'
    good.write_text('/**:\n  ros__parameters:\n    scenario: mine\n    m1_kg: 20\n')
    sc = scenario.load(str(good), dict([scenario.parse_override('m2_kg=50.5')]))
    assert (sc.scenario, sc.m1_kg, sc.m2_kg) == ('mine', 20.0, 50.5)
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    m1_kg: [1, 2\n')
    with pytest.raises(ConfigurationError, match='malformed YAML'):
        scenario.load(str(bad))
    flat = tmp_path / 'flat.yaml'
    flat.write_text('m1_kg: 20.0\n')
    with pytest.raises(ConfigurationError, match='ros__parameters'):
        scenario.load(str(flat))
    with pytest.raises(ConfigurationError, match='unknown scenario'):
        scenario.load('no-such-scenario')
    with pytest.raises(ConfigurationError, match='--set'):
        scenario.parse_override('m1_kg')
