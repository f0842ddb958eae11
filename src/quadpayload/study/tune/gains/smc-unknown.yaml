# tuned gains of smc-unknown: best trial 35 of 40, training score 0.0973 (2 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune smc-unknown --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 3/24 tuned, 0/24 default (3 draws won, 0 lost)
extends: field-smc-unknown
name: smc-unknown-tuned
description: smc-unknown with the gains of quadpayload tune (best of 40 trials)
controller:
  lambda: 2.7808705854302724
  eta: 2.3550298227310145
  surfaces:
    a12: 1.3914538723677856
  epsilon: 19.863166253305412
  kappa: 0.06464509853524776
