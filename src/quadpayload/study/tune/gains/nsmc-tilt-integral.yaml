# tuned gains of nsmc-tilt-integral: best trial 23 of 40, training score 1.0298 (24 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune nsmc-tilt-integral --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 23/24 tuned, 8/24 default (15 draws won, 0 lost)
extends: field-nsmc
name: nsmc-tilt-integral-tuned
description: nsmc-tilt-integral with the gains of quadpayload tune (best of 40 trials)
controller:
  tracking: tilt
  tilt:
    force_estimate: network
    filter_rate: 4.866799676180851
  network:
    mode: residual
  surface: integral
  lambda: 1.6509701693507248
  eta: 5.378664123048007
  surfaces:
    a12: 1.193824360872225
  gamma: 1.0506828648693916
  k_n: 0.0049749926873415475
