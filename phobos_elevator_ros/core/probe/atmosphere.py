"""Mars's exponential atmosphere, its oblateness (J2) and the probe's aerodynamic loads.

The compiled kernels the probe's flight calls (docs/model.md, "Entry, descent and landing").
Constants (each a scenario default):
- surface density 0.020 kg/m^3 and scale height 11.1 km: NASA NSSDC Mars Fact Sheet
  (D. R. Williams, nssdc.gsfc.nasa.gov/planetary/factsheet/marsfact.html);
- rotation 7.088218e-5 rad/s: the sidereal day, W' = 350.891982443297 deg/day of the IAU
  WGCCRE 2015 report (Archinal et al. 2018, Celest. Mech. Dyn. Astron. 130:22);
- J2 = 1.96045e-3 for the equatorial radius 3396.2 km: NSSDC Mars Fact Sheet (J2 1960.45e-6,
  from Konopliv et al. 2006, Icarus 182, 23-50);
- Sutton-Graves constant of a CO2-N2 atmosphere 1.9027e-4 kg^0.5/m: Sutton & Graves (1971),
  "A general stagnation-point convective-heating equation for arbitrary gas mixtures",
  NASA TR R-376;
- standard gravity 9.80665 m/s^2 (3rd CGPM, 1901), for decelerations in Earth g.
"""

import math

from ..integration.kernel_cache import njit

SURFACE_DENSITY = 0.020           # kg/m^3
SCALE_HEIGHT = 11.1e3             # m
ROTATION_RATE = 7.088218e-5       # rad/s, sidereal
J2 = 1.96045e-3                   # with MARS_EQUATORIAL_RADIUS
SUTTON_GRAVES_MARS = 1.9027e-4    # kg^0.5 / m
STANDARD_GRAVITY = 9.80665        # m/s^2

# the layout of the aerodynamic block that follows MarsPhobosOrbit.packed in the flight's
# parameters (`probe_propagator.flight_parameters`)
A_RADIUS = 7          # Mars's radius R, where the altitude is 0, m
A_J2 = 8              # J2 R_J2^2, R_J2 the radius J2 is given with, m^2 (0: a point mass)
A_DRAG = 9            # 1: the atmosphere acts in this leg, 0: it does not
A_DENSITY = 10        # density at the surface, times the density scale, kg/m^3
A_SCALE_HEIGHT = 11   # m
A_OMEGA = 12          # the atmosphere's rotation rate about the orbit normal, rad/s
A_BETA = 13           # ballistic coefficient m / (C_D A), kg/m^2
A_LIFT = 14           # lift-to-drag ratio
A_TOP = 15            # radius of the atmosphere's top (the entry interface), m
A_NOSE = 16           # nose radius, m
A_HEAT = 17           # Sutton-Graves constant, kg^0.5/m
N_AERO = 18           # length of the whole parameter array


@njit(cache=True)
def j2_acceleration(gm: float, j2r2: float, px: float, py: float):
    """Equatorial J2 pull, -(3/2) J2 GM R^2 / d^4 along (px, py)/d (Mars at the origin).

    From the potential -GM/d (1 - J2 (R/d)^2 P2(sin lat)) at latitude 0, P2(0) = -1/2.
    """
    d2 = px * px + py * py
    k = 1.5 * j2r2 * gm / (d2 * d2 * math.sqrt(d2))
    return -k * px, -k * py


@njit(cache=True)
def j2_potential(gm: float, j2r2: float, d: float) -> float:
    """Equatorial J2 potential energy per mass, -J2 GM R^2 / (2 d^3) (P2(0) = -1/2)."""
    return -0.5 * j2r2 * gm / (d * d * d)


@njit(cache=True)
def density(params, d: float) -> float:
    """Return the density rho0 exp(-(d - R) / H) below the top radius, 0 above, kg/m^3."""
    if d > params[A_TOP]:
        return 0.0
    return params[A_DENSITY] * math.exp(-(d - params[A_RADIUS]) / params[A_SCALE_HEIGHT])


@njit(cache=True)
def relative_velocity(fdot: float, mu_rdot: float, omega: float, px: float, py: float,
                      vx: float, vy: float):
    """Velocity relative to the air (rotating at omega about z), in rotating-frame axes.

    (vx + mu rdot + (omega - fdot) py, vy - (omega - fdot) px): the velocity relative to Mars
    of `rotating_frame.to_mars_inertial` less omega x (px, py).
    """
    w = omega - fdot
    return vx + mu_rdot + w * py, vy - w * px


@njit(cache=True)
def aero_acceleration(params, rho: float, px: float, py: float, ux: float, uy: float):
    """Drag -rho |u| u / (2 beta) and lift L/D times its size across u, away from Mars."""
    speed = math.hypot(ux, uy)
    k = rho * speed / (2.0 * params[A_BETA])
    ax, ay = -k * ux, -k * uy
    lift = params[A_LIFT]
    if lift != 0.0:
        nx, ny = -uy, ux                      # u turned by +90 degrees, |n| = |u|
        if nx * px + ny * py < 0.0:
            nx, ny = -nx, -ny
        ax += lift * k * nx
        ay += lift * k * ny
    return ax, ay


@njit(cache=True)
def heat_flux(params, rho: float, speed: float) -> float:
    """Sutton-Graves stagnation-point convective heat flux k sqrt(rho / r_n) V^3, W/m^2."""
    return params[A_HEAT] * math.sqrt(rho / params[A_NOSE]) * speed * speed * speed
