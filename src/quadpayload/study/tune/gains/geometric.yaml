# tuned gains of geometric: best trial 19 of 40, training score 1.0293 (24 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune geometric --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 22/24 tuned, 20/24 default (2 draws won, 0 lost)
extends: field-nsmc
name: geometric-tuned
description: geometric with the gains of quadpayload tune (best of 40 trials)
controller:
  kind: geometric
  payload_integral: true
  payload_bandwidth: 1.2878912341881172
  cable_bandwidth: 2.7538100039920494
  attitude_bandwidth: 17.911186516169423
  damping: 1.2126914568888498
reference:
  smooth_start: 5.0
