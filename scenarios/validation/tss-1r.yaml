# Validation geometry of the TSS-1R flight (STS-75, 1996-02-25): the open-circuit EMF of a
# 19.7 km insulated tether along a 28.5° orbit at about 300 km.  docs/validation.md lists every
# setting, its source, and the figures edtsim prints.  Nothing here is tuned.
name: tss-1r
description: >-
  TSS-1R geometry: 19.7 km insulated tether upward from a Shuttle-class host (1e5 kg), circular
  300 km (a = 6671.2 km), i = 28.5 deg, RAAN 0 from the vernal equinox at 1996-02-25T00:00Z,
  F10.7 = 70, IGRF epoch 1996, co-rotating plasma velocity, open circuit; one day at 10 s.
start: 1996-02-25T00:00:00Z
duration_days: 1
dt_s: 10
master: gauss-seidel
record: true

orbit:
  frame: inertial               # X toward the vernal equinox, Θ = GMST (sidereal), the Sun moves
  initial_altitude_km: 293.063  # a = 6671.2 km: 300 km above a 6371.2 km mean radius (edtsim: R_E = 6378.137 km)
  initial_eccentricity: 0.0
  initial_inclination_deg: 28.5
  initial_raan_deg: 0
  initial_arg_perigee_deg: 0
  initial_true_anomaly_deg: 0
  vehicle_mass_kg: 1.0e+5       # Shuttle-class host
  ballistic_coefficient: 1136   # kg/m², the TEMPEST cases' value
  drag_atmosphere: inertial

environment:
  igrf_epoch: 1996.0            # IGRF at epoch 1996
  f107_override: 70             # solar minimum
  atmosphere_model: msis
  ionosphere_model: pyiri

controller:
  strategy: idle                # open circuit: no current, the EMF only

tether:
  length_km: 19.7               # deployed length of TSS-1R
  anode_model: contactor        # insulated tether (the anode model is unused in open circuit)
  velocity_frame: corotating    # EMF with the co-rotating plasma velocity v − ω_E × r
