# Controller parameter mismatch: the controllers' nominal mass and inertias drawn within +-30 % of
# the plant's (m = 1.1 kg, I_x = I_y = 1.22, I_z = 2.22). SMC known uses the true model, so it is
# the reference; SMC unknown and NSMC see the mismatch. P1 and P2: 2 x 15 x 3 = 90 runs of 40 s.
name: parameter-mismatch
description: "nominal mass and inertias +-30 %, three controllers, P1 and P2"
base: paper-smc-unknown
controllers: [smc_known, smc_unknown, nsmc]
runs: 15
seed: 7
log_interval: 0.1
set:
  sim.t_final: 40.0
vary:
  plant.model: [paper, cable]
  controller.nominal.mass: {uniform: {low: 0.77, high: 1.43}}
  controller.nominal.ix: {uniform: {low: 0.854, high: 1.586}}
  controller.nominal.iy: {uniform: {low: 0.854, high: 1.586}}
  controller.nominal.iz: {uniform: {low: 1.554, high: 2.886}}
