"""The chain's compiled loop runs in chunks (issue 19): progress and signals between them.

Chunks of any size give the same run, progress comes in simulated time between the reel law's
marks, and a SIGINT arriving inside the compiled loop is a KeyboardInterrupt once it returns
(it was `SystemError: CPUDispatcher(<function _run>) returned a result with an exception set`).
"""

import os
import signal
import threading

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.lumped import integrator as lumped_integrator
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import run_prescribed
import pytest

SHORT = {'tether_model': 'lumped', 'reel_target_m': 3000.0}


def short_run(monkeypatch, chunk_work: int, progress=None):
    monkeypatch.setattr(lumped_integrator, 'CHUNK_WORK', chunk_work)
    return run_prescribed(scenario.load('classical-ascent', SHORT), progress)


def test_chunks_of_any_size_give_the_same_run(monkeypatch):
    whole = short_run(monkeypatch, 10 ** 12)          # one call per topology: as before
    chunked = short_run(monkeypatch, 20)              # 10 steps a call (2 nodes)
    for name, column in whole.series.items():
        np.testing.assert_array_equal(chunked.series[name], column, err_msg=name)
    for name, column in whole.nodes.items():
        np.testing.assert_array_equal(chunked.nodes[name], column, err_msg=name)
    assert chunked.summary['solver']['rhs_evals'] == whole.summary['solver']['rhs_evals']
    assert chunked.summary['lumped'] == whole.summary['lumped']


def test_progress_comes_between_the_marks_in_simulated_time(monkeypatch):
    s = scenario.load('classical-ascent', SHORT)
    t_end, _, marks, _ = simulation.schedule(s, simulation.build_elevator(s)[1])
    calls = []
    short_run(monkeypatch, 20, lambda t, end: calls.append((t, end)))
    times = [t for t, _ in calls]
    assert {end for _, end in calls} == {t_end}
    assert times == sorted(times) and times[-1] == pytest.approx(t_end, abs=1e-9)
    between = [t for t in times if not np.isclose(t, marks, rtol=0, atol=1e-9).any()]
    assert len(between) > len(marks) / 2      # before: one call per mark, none between


def test_a_sigint_inside_the_compiled_loop_is_a_keyboard_interrupt():
    # the chunks of 1000 m elements on the hovering ascent run for minutes in compiled code
    s = scenario.load('hovering-ascent', {'tether_model': 'lumped',
                                          'tether_max_element_m': 1000.0})
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    calls = []

    def progress(t, t_end):
        calls.append(t)
        if len(calls) == 1:
            timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            run_prescribed(s, progress)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
