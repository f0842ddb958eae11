# tuned gains of smc-unknown-integral: best trial 36 of 40, training score 0.9851 (23 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune smc-unknown-integral --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 21/24 tuned, 2/24 default (19 draws won, 0 lost)
extends: field-smc-unknown
name: smc-unknown-integral-tuned
description: smc-unknown-integral with the gains of quadpayload tune (best of 40 trials)
controller:
  surface: integral
  lambda: 2.010987523220726
  eta: 2.2093823303293068
  surfaces:
    a12: 0.9000900126997347
  epsilon: 23.31723338766328
  kappa: 0.5472817720676312
