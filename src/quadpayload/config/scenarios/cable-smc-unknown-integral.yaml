# cable-smc-unknown with integral sliding surfaces (docs/controllers.md): the coupled surfaces gain
# an integral of the position error, all gains placed as a quadruple pole at -lambda.
extends: cable-smc-unknown
name: cable-smc-unknown-integral
description: "cable-smc-unknown with integral sliding surfaces on s2, s3"
controller:
  surface: integral
