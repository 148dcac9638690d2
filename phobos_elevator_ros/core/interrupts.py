"""Signals held back while compiled code runs, answered when it returns.

A Python signal handler that raises (SIGINT's `KeyboardInterrupt`) while a Numba function runs
leaves an exception set under a returned result: `SystemError: CPUDispatcher(...) returned a
result with an exception set`. `deferred_signals` records SIGINT and SIGTERM instead, and calls
their own handlers once the compiled call is back, so the exception is raised in Python, as
between two chunks of the rigid run. Only in the main thread (where Python runs handlers), and
only for handlers that are Python callables.
"""

from contextlib import contextmanager
import signal
import threading

DEFERRED = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def deferred_signals():
    """Record SIGINT/SIGTERM inside the block; call their handlers (the first one) on leaving."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handlers = {number: signal.getsignal(number) for number in DEFERRED}
    handlers = {number: h for number, h in handlers.items() if callable(h)}
    caught = []
    for number in handlers:
        signal.signal(number, lambda received, frame: caught.append(received))
    try:
        yield
    finally:
        for number, handler in handlers.items():
            signal.signal(number, handler)
    for number in caught[:1]:
        handlers[number](number, None)
