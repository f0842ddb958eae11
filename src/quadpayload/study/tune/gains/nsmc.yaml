# tuned gains of nsmc: best trial 1 of 40, training score 0.0942 (2 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune nsmc --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 3/24 tuned, 0/24 default (3 draws won, 0 lost)
extends: field-nsmc
name: nsmc-tuned
description: nsmc with the gains of quadpayload tune (best of 40 trials)
controller:
  lambda: 2.7901600652688447
  eta: 4.123911075871946
  surfaces:
    a12: 7.510019285528414
  gamma: 0.17399938876760998
  k_n: 0.00743498961937341
