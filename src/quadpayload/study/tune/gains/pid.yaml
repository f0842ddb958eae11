# tuned gains of pid: best trial 34 of 40, training score 1.0337 (24 of 24 training runs succeeded)
# budget: 40 trials x 24 runs of 60 s
# made by: quadpayload tune pid --trials 40 --seed 0 --sampler tpe --axes nominal,wind,payload_mass,trajectory --repetitions 2 --t-final 60 --held-out 2 --batch 1 --out DIR
# held-out (field study seed 1, paired): success 24/24 tuned, 2/24 default (22 draws won, 0 lost)
extends: field-nsmc
name: pid-tuned
description: pid with the gains of quadpayload tune (best of 40 trials)
controller:
  kind: pid
  position_bandwidth: 1.9854885208140682
  attitude_bandwidth: 5.214627397881618
  max_tilt: 1.1057923500067524
  max_angular_acceleration: 21.097124118486
  position_integral_limit: 26.1174813176232
  attitude_integral_limit: 0.11061975854017625
reference:
  smooth_start: 5.0
