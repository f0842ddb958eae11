"""P1, the paper's interconnection model: eq. 8 with SPEC R4, R5, R6.

Physically dubious, and implemented as printed (SPEC §4): the neighbours' attitude inputs u2, u3
act on quad i as horizontal forces (a direct feed-through), every quad carries the full payload
weight, and the neighbours' thrust pushes quad i up. There is no payload state.

- R4: alpha_j = alpha^d and beta_j = beta_j^d (nothing in the model defines them otherwise).
- R5: which input forms F_x and F_y is set by ``SY_FX_SRC`` / ``SY_FY_SRC``: by default the input
  of the channel that controls that axis ("channel" mapping; u3 -> F_x, u2 -> F_y under the
  standard pairing of R7); the printed reading u2 -> F_x, u3 -> F_y is the "literal" switch.
- R6: the forces depend on the neighbours' current inputs, so the engine computes every quad's
  input first and then calls :func:`paper_forces`.
"""

from __future__ import annotations

from .. import layout as L
from ..numerics import kernel


@kernel(inline="always")
def paper_forces(u, sy, beta_cs, fext):
    """External forces of eq. 8 on every quad: ``fext[i] = (-F_xi, -F_yi, +F_zi)`` [N].

    Parameters
    ----------
    u : (N, 4) inputs of all quads.
    sy : system vector (layout ``SY_*``).
    beta_cs : (N, 2) cos and sin of the desired azimuths beta_j^d (constants by R4).
    fext : (N, 3) output.
    """
    n = u.shape[0]
    src_x = int(sy[L.SY_FX_SRC])
    src_y = int(sy[L.SY_FY_SRC])
    sin_alpha = sy[L.SY_SIN_ALPHA]
    weight = sy[L.SY_ML] * sy[L.SY_G]
    sum_x = 0.0
    sum_y = 0.0
    sum_z = 0.0
    for j in range(n):
        sum_x += beta_cs[j, 0] * u[j, src_x]
        sum_y += beta_cs[j, 1] * u[j, src_y]
        sum_z += u[j, 0]
    for i in range(n):
        # sum over j != i: the full sum minus quad i's own term
        fext[i, 0] = -(sum_x - beta_cs[i, 0] * u[i, src_x])
        fext[i, 1] = -(sum_y - beta_cs[i, 1] * u[i, src_y])
        fext[i, 2] = sin_alpha * (sum_z - u[i, 0]) - weight
