# The practitioner's baseline on the cable plant P2: a cascaded PID per quad (position ->
# thrust and attitude -> attitude) with the payload's weight share fed forward and anti-windup
# (docs/baselines.md), from a 5 s smooth start.
extends: cable-nsmc
name: cable-pid
description: "cascaded PID with anti-windup on the cable plant P2, 5 s smooth start"
reference:
  smooth_start: 5.0
controller:
  kind: pid
