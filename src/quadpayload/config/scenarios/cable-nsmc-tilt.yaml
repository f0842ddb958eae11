# cable-nsmc with the tilt feed-forward (docs/controllers.md): the hybrid NSMC learns the residual
# over the nominal rigid body, and its estimate of the cable force sets the desired roll and pitch.
extends: cable-nsmc
name: cable-nsmc-tilt
description: "cable-nsmc with a tilt feed-forward from the residual network's force estimate"
controller:
  tracking: tilt
  tilt:
    force_estimate: network
  network:
    mode: residual
