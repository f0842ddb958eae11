# cable-smc-known under field conditions (docs/model.md, docs/wind.md): the generic 1 kg quadrotor,
# four rotors with force limits and a first-order lag, motion-capture sensing (docs/sensors.md),
# moderate Dryden turbulence over a 2 m/s mean wind, control sampled at 200 Hz without delay.
extends: cable-smc-known
name: field-smc-known
description: "cable-smc-known with a 1 kg frame, rotor limits and lag, mocap sensing, wind and turbulence, 200 Hz control"
quadrotor:
  preset: generic-1kg
actuators:
  model: rotors
sensors:
  preset: mocap
environment:
  model: wind
  wind:
    mean: [2.0, 0.0, 0.0]
    turbulence: dryden
    intensity: moderate
sim:
  control: sampled
  control_rate: 200
  control_delay: 0.0      # s, a whole number of 5 ms periods (docs/conventions.md)
