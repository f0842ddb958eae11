# cable-nsmc-tilt on the rigid plant with the rigid-geometric box: the formation is placed about
# the attachment points; the NSMC has no term for the payload's attitude.
extends: cable-nsmc-tilt
name: rigid-nsmc-tilt
description: "cable-nsmc-tilt carrying the rigid 1 kg box, formation about its attachment points"
formation:
  n: 4
payload:
  mass: 1.0
plant:
  model: rigid
initial:
  quad_positions: null
