# Validation against TEMPEST (a public C tethered-satellite electrodynamics program): its
# documented bare-tether generator case, reproduced setting by setting (docs/validation.md
# lists every value, where it comes from and what edtsim prints).  Nothing here is tuned.
name: tempest-bare-generator-1deg
description: >-
  TEMPEST bare generator: 20 km x 2 mm bare aluminium tether upward from the host, fixed 180 ohm
  load, tether at 20 C, circular 300 km (a = 6671.2 km) at 1 deg, RAAN 0 from the vernal equinox
  at 1990-04-15T00:00Z, IGRF degree 10 epoch 1990, F10.7 = 110.6, MSIS, no J2; one day at 10 s.
start: 1990-04-15T00:00:00Z
duration_days: 1
dt_s: 10
master: gauss-seidel
record: true

orbit:
  frame: inertial               # X toward the vernal equinox, Θ = GMST (sidereal), the Sun moves
  # a = 6671.2 km = 300 km above TEMPEST's 6371.2 km mean Earth radius; edtsim's altitude is
  # measured from R_E = 6378.137 km, so the same orbit is 293.063 km up in edtsim's convention
  initial_altitude_km: 293.063
  initial_eccentricity: 0.0
  initial_inclination_deg: 1
  initial_raan_deg: 0           # from the vernal equinox: the host starts at the ascending node, ≈157° E
  initial_arg_perigee_deg: 0
  initial_true_anomaly_deg: 0
  vehicle_mass_kg: 1.0e+5
  ballistic_coefficient: 1136   # kg/m²: m/(C_D A), C_D A = 88.0 m²
  drag_atmosphere: inertial     # drag with the inertial velocity
  zonal_degree: 0               # no zonal harmonics (J2 off)

environment:
  igrf_epoch: 1990.0            # IGRF (DGRF-1990) at epoch 1990, not the run's date
  igrf_degree: 10               # to degree 10
  f107_override: 110.6          # F10.7 given directly to the ionosphere (PyIRI) and MSIS
  atmosphere_model: msis        # NRLMSIS 2.1
  ionosphere_model: pyiri

controller:
  strategy: fixed_load
  load_resistance: 180          # ohm, fixed load: no power tracking

tether:
  length_km: 20
  diameter_mm: 2
  conductor_density: 2700       # aluminium
  anode_model: bare             # bare tether, OML collection, upward from the host at the lower end
  ion_collection: true          # OML ions on the negative part (FLAG B9), O+
  ion_mass_number: 16
  thermal_model: fixed          # tether at a fixed 20 °C: R and L from it, no thermal ODE
  fixed_temperature: 293.15
  cathode_model: ideal          # no contactor model: ideal contact at the host end (ΔV_C = 0)
  impedance_model: fixed        # and no radiation impedance in the circuit (Z_I = 0)
  impedance_fixed: 0
  velocity_frame: corotating    # EMF with the co-rotating plasma velocity v − ω_E × r, B at the host
