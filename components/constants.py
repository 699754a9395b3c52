"""Physical constants and global conventions (model-notes §0).

CODATA 2018 values for the fundamental constants; the Earth constants are the FLAGged
choices of model-notes §0 (μ_E and R_E are not stated in the thesis).
"""

import math

E_CHARGE = 1.602176634e-19  # C, elementary charge
M_E = 9.1093837015e-31  # kg, electron mass
M_P = 1.67262192369e-27  # kg, proton mass (ion mass = μ m_p, eq 16b)
AMU = 1.66053906660e-27  # kg, atomic mass constant (ion mass numbers: O+ 16)
EPS0 = 8.8541878128e-12  # F/m, vacuum permittivity
K_B = 1.380649e-23  # J/K, Boltzmann constant
SIGMA_SB = 5.670374419e-8  # W/(m2 K4), Stefan-Boltzmann constant
G0 = 9.80665  # m/s2, standard gravity (for Isp)

MU_EARTH = 3.986004e14  # m3/s2, FLAG (model-notes §0): not stated in the thesis
R_EARTH = 6378.137e3  # m, equatorial radius, FLAG (model-notes §0)
# Zonal harmonics (eq 126); standard values (the thesis cites the same magnitudes).
J2 = 1.08263e-3
J3 = -2.532e-6
J4 = -1.6109e-6
#: Earth rotation rate of the thesis: 2π per (solar) day (§4.2.1).
OMEGA_EARTH_THESIS = 2.0 * math.pi / 86400.0
#: Sidereal rotation rate (option for the co-rotating plasma / atmosphere).
OMEGA_EARTH_SIDEREAL = 7.2921150e-5

SOLAR_CONSTANT = 1353.0  # W/m2 (eq 99)
EARTH_IR = 237.0  # W/m2 (eq 100a)
ALBEDO = 0.3  # (eq 101)

SECONDS_PER_DAY = 86400.0
SECONDS_PER_YEAR = 365.25 * 86400.0

#: Default epoch of every component that needs one: 1980-04-15T00:00:00 UTC, the start of
#: the thesis baseline scenario (April, model-notes §0; 1980 field, FLAG F1; 00:00 UT, FLAG O1).
DEFAULT_EPOCH_UNIX = 324604800.0
