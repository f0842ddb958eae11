# Payload mass 0.1 - 1.5 kg (uniform), the three controllers on P1 (paper, eq. 8) and P2 (cable).
# 2 plants x 15 draws x 3 controllers = 90 runs of 40 s.
#   quadpayload sweep examples/sweeps/payload-mass.yaml --out sweeps/payload-mass
name: payload-mass
description: "payload mass 0.1-1.5 kg, SMC known / SMC unknown / NSMC, P1 and P2"
base: paper-smc-unknown
controllers: [smc_known, smc_unknown, nsmc]
runs: 15
seed: 2024
log_interval: 0.1
set:
  sim.t_final: 40.0
vary:
  plant.model: [paper, cable]
  payload.mass: {uniform: {low: 0.1, high: 1.5}}
