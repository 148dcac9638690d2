"""The lumped-mass tether (elastic, massive): chain model, integrators, run."""
