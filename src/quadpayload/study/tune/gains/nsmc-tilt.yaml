# tuned gains of nsmc-tilt: best trial 28 of 40, training score 0.9883 (23 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune nsmc-tilt --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 21/24 tuned, 2/24 default (19 draws won, 0 lost)
extends: field-nsmc
name: nsmc-tilt-tuned
description: nsmc-tilt with the gains of quadpayload tune (best of 40 trials)
controller:
  tracking: tilt
  tilt:
    force_estimate: network
    filter_rate: 6.352934232245178
  network:
    mode: residual
  lambda: 2.955854518906246
  eta: 7.95839176759225
  surfaces:
    a12: 0.8067884685639762
  gamma: 0.389472009098227
  k_n: 0.0013574233743329305
