# Thesis §5.7.1 (point design): the power mode tuned to a mean thrust of 4 N over the run.
# Design point: `target` makes `edtsim run` solve controller.setpoint (W) by repeated
# full runs (edtsim/design_point.py); the setpoint below is only the start value.
name: thruster-power-mean4N
description: >-
  Thesis §5.7.1: contactor thruster, constant power, set point solved for a mean thrust of 4 N.
start: 1980-04-15T00:00:00Z    # April 1980, 00:00 UT: the baseline (model-notes FLAG orbit, F1, O1)
duration_h: 24.14              # 16 orbits at 300 km (model-notes §15, FLAG E2)
dt_s: 10                       # RK4 step (FLAG O3: 10-30 s)
master: gauss-seidel
record: true
target:
  mean_thrust_N: 4               # design point: thrust.mean_N = 4 N
orbit:
  initial_altitude_km: 300      # circular (model-notes FLAG orbit)
  initial_inclination_deg: 1
  vehicle_mass_kg: 1.0e+5         # FLAG vehicle mass
environment:
  sunspot_number: 60             # §3.2
controller:
  strategy: thruster_power
  setpoint: 30000                # W; start value of the design point
  ion_current: 2.0             # A: §5.7.1, 2 A is the best choice for currents of 4-7 A
tether:
  length_km: 20
  diameter_mm: 2
  anode_model: contactor         # plasma contactor, Gerver et al. (§2.3.1, eq. 24)
  ionization_fraction: 0.99999   # fully ionized internally (FLAG N8)
power:
  thruster_source: external      # FLAG E4
