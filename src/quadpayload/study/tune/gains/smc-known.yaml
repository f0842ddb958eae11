# tuned gains of smc-known: best trial 34 of 40, training score 0.0941 (2 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune smc-known --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 2/24 tuned, 0/24 default (2 draws won, 0 lost)
extends: field-smc-known
name: smc-known-tuned
description: smc-known with the gains of quadpayload tune (best of 40 trials)
controller:
  lambda: 2.994712653087118
  eta: 5.544621860261961
  surfaces:
    a12: 2.0015348350956756
