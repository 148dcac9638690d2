"""Physical constants of the Mars-Phobos system (SI units), each a scenario default.

Sources (values as given in the project's design issue, traced to):
- GM of Mars 42828.37 km^3/s^2 and GM of Phobos 7.087e-4 km^3/s^2: Jacobson & Lainey (2014),
  "Martian satellite orbits and ephemerides", Planet. Space Sci. 102, 35-44 (MAR097 fit), as
  tabulated in JPL Solar System Dynamics' planetary and satellite physical parameters.
- Phobos semi-major axis 9376 km and eccentricity 0.0151: JPL Solar System Dynamics,
  "Planetary Satellite Mean Elements" (MAR097 ephemeris).
- Mars equatorial radius 3396.2 km and mean (volumetric) radius 3389.5 km: IAU WGCCRE 2015
  report, Archinal et al. (2018), Celest. Mech. Dyn. Astron. 130:22.
- Phobos's semi-axes 13.0 km (long, towards Mars: the anchor's default distance from Phobos's
  centre), 11.4 km and 9.1 km (the scene's ellipsoid):
  Willner et al. (2014), "Phobos' shape and topography models", Planet. Space Sci. 102, 51-59
  (tri-axial ellipsoid 13.0 x 11.4 x 9.1 km).
- Entry interface 125 km: the altitude conventionally used for the top of the Martian
  atmosphere in entry, descent and landing analyses (e.g. Mars Pathfinder, MSL).
"""

GM_MARS = 42828.37e9          # m^3 s^-2
GM_PHOBOS = 7.087e-4 * 1e9    # m^3 s^-2
PHOBOS_SEMI_MAJOR_AXIS = 9376.0e3   # m
PHOBOS_ECCENTRICITY = 0.0151
MARS_EQUATORIAL_RADIUS = 3396.2e3   # m
MARS_MEAN_RADIUS = 3389.5e3         # m
PHOBOS_LONG_SEMI_AXIS = 13.0e3      # m
PHOBOS_INTERMEDIATE_SEMI_AXIS = 11.4e3   # m, along the orbit
PHOBOS_SHORT_SEMI_AXIS = 9.1e3      # m, along the orbit normal
ENTRY_INTERFACE_ALTITUDE = 125.0e3  # m, conventional top of the Martian atmosphere for entry
