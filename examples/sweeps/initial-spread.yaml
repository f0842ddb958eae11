# Initial position spread: each quad's horizontal start position drawn around the paper's
# (0, 5), (-3, 3.5), (2, 2) m with a 1 m standard deviation. P1 and P2: 2 x 15 x 3 = 90 runs of 40 s.
name: initial-spread
description: "initial horizontal positions +- 1 m (normal), three controllers, P1 and P2"
base: paper-smc-unknown
controllers: [smc_known, smc_unknown, nsmc]
runs: 15
seed: 11
log_interval: 0.1
set:
  sim.t_final: 40.0
vary:
  plant.model: [paper, cable]
  initial.quad_positions.0.0: {normal: {mean: 0.0, std: 1.0}}
  initial.quad_positions.0.1: {normal: {mean: 5.0, std: 1.0}}
  initial.quad_positions.1.0: {normal: {mean: -3.0, std: 1.0}}
  initial.quad_positions.1.1: {normal: {mean: 3.5, std: 1.0}}
  initial.quad_positions.2.0: {normal: {mean: 2.0, std: 1.0}}
  initial.quad_positions.2.1: {normal: {mean: 2.0, std: 1.0}}
