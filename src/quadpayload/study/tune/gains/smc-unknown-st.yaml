# tuned gains of smc-unknown-st: best trial 29 of 40, training score 0.0987 (2 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune smc-unknown-st --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 3/24 tuned, 0/24 default (3 draws won, 0 lost)
extends: field-smc-unknown
name: smc-unknown-st-tuned
description: smc-unknown-st with the gains of quadpayload tune (best of 40 trials)
controller:
  switching: super_twisting
  lambda: 2.9752307087768575
  eta: 1.396036500646445
  surfaces:
    a12: 1.9936107171169293
  epsilon: 2.118920369965897
