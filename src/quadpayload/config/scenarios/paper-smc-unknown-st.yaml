# paper-smc-unknown with super-twisting switching (docs/controllers.md): the second-order sliding
# mode of Levant, continuous in u, gains from epsilon (k1 = 1.5 sqrt(eps), k2 = 1.1 eps).
extends: paper-smc-unknown
name: paper-smc-unknown-st
description: "paper-smc-unknown with super-twisting in place of sat"
controller:
  switching: super_twisting
