"""The rigid (massless, inextensible) two-segment tether: model, integrator, run."""
