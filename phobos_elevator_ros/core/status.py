"""Status codes of the compiled integrators and the kinds of event they report, in one place.

The kernels use the plain ints below: Numba freezes module-level ints into the compiled code,
and an event row is a tuple of floats, which an IntEnum member cannot enter in compiled code.
`Status` and `EventKind` are the same values with names, for the Python side; `EventKind.label`
is the event's name in messages, summaries and diagnostics.
"""

from enum import IntEnum, unique


@unique
class Status(IntEnum):
    """How a compiled step or run ended (scipy's `OdeSolver.status` as one small enum)."""

    ACCEPTED = 0         # dop853: the step was accepted
    STOPPED = 1          # a stopping event ended the run (its event is the run's detail)
    STEP_TOO_SMALL = 2   # dop853: the step size fell below 10 ulp of t
    NON_FINITE = 3       # dop853: the new state is not finite
    GUARD = 4            # the model's guard (a length) reached zero or below
    DONE = 5             # the run reached its stop time


@unique
class EventKind(IntEnum):
    """What an event row reports.

    The probe's four come first: each is also the index of its event function in
    `probe_propagator`.
    """

    MARS_SURFACE = 0     # probe: distance to Mars's centre down to the surface radius
    PHOBOS_SURFACE = 1   # probe: inside Phobos's bounding sphere
    ENTRY_INTERFACE = 2  # probe: down through the entry interface
    PERIAPSIS = 3        # probe: the distance to Mars at a minimum
    SLACK = 4            # rigid: a segment's tension reached zero
    SWING_LIMIT = 5      # rigid: |theta_i| reached the scenario's max_swing_rad
    SLACK_START = 6      # chain: an element of the segment went slack
    TAUT_AGAIN = 7       # chain: every element of the segment taut again
    SNAP = 8             # chain: the first top-tension peak after TAUT_AGAIN
    SWING = 9            # chain: an extremum of a chord's in-plane angle
    TETHER_BREAK = 10    # chain: an element beyond the breaking load
    PHOBOS_IMPACT = 11   # chain: a node inside the sphere of radius R_A about Phobos

    @property
    def label(self) -> str:
        """The name as the outputs write it: 'slack', 'swing_limit', 'tether_break', ..."""
        return self.name.lower()


# the same values for the compiled kernels (test_core_status checks them against the enums)
ACCEPTED, STOPPED, STEP_TOO_SMALL, NON_FINITE, GUARD, DONE = (int(s) for s in Status)
(MARS_SURFACE, PHOBOS_SURFACE, ENTRY_INTERFACE, PERIAPSIS, SLACK, SWING_LIMIT, SLACK_START,
 TAUT_AGAIN, SNAP, SWING, TETHER_BREAK, PHOBOS_IMPACT) = (int(k) for k in EventKind)
