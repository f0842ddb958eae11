"""The NSMC's network, eqs. 23-24 and 27, with errata R12 and R14.

Per quad one network with six outputs ``f_hat = theta_hat^T tanh(H^T varpi)``: H (n x h) fixed,
drawn from U(-1, 1) by a seeded ``numpy.random.Generator``; theta_hat (6 x h) adapted, starting at
zero. Output k is trained by the surface that contains it (R12): f1 -> s1 (a11), f2, f3 -> s2
(a21, a23), f4, f5 -> s3 (a31, a33), f6 -> s4 (a41).
"""

from __future__ import annotations

import numpy as np

from quadpayload.core import layout as L
from quadpayload.core.numerics import kernel, tanh
from quadpayload.core.simd import add4, fma4, hsum4, load4, mul4, store4, zeros4

N_OUT = 6          # network outputs f1..f6
N_IN = 19          # network inputs (R12), see network_inputs

INPUT_NAMES = ("e_x", "e_y", "e_z", "e_xdot", "e_ydot", "e_zdot", "phi", "theta",
               "psi - psi_d", "phidot", "thetadot", "psidot", "xdot", "ydot", "zdot",
               "formation_e_x", "formation_e_y", "formation_e_z", "bias")


def hidden_weights(rng: np.random.Generator, n_quads: int, hidden_units: int) -> np.ndarray:
    """Fixed random input-layer weights H, U(-1, 1), one (n x h) matrix per quad (R12)."""
    return rng.uniform(-1.0, 1.0, size=(n_quads, N_IN, hidden_units))


@kernel(inline="always")
def network_inputs(y, i, n, ref, e_pos, e_vel, e_sum, p, out):
    """Inputs varpi_i of quad i (Remark 3.3, R12), scaled to O(1).

    Own position and velocity errors, roll, pitch and yaw relative to psi_d, body rates,
    velocity, the mean over neighbours of the relative formation error (e_p,j - e_p,i), bias 1.
    Never absolute x, y (they ramp with t) and never the current input (algebraic loop). The
    neighbour term is a mean, not a list, so the input size does not grow with N.
    """
    b = L.NX * i
    sp = p.inv_scale_pos
    sv = p.inv_scale_vel
    sa = p.inv_scale_ang
    sr = p.inv_scale_rate
    mean_neighbour = sp / (n - 1)
    for a in range(3):
        out[a] = e_pos[i, a] * sp
        out[3 + a] = e_vel[i, a] * sv
        out[9 + a] = y[b + 9 + a] * sr
        out[12 + a] = y[b + 6 + a] * sv
        # mean_j!=i (e_j - e_i) = (sum_j e_j - n e_i) / (n - 1); e_sum is precomputed once
        out[15 + a] = (e_sum[a] - n * e_pos[i, a]) * mean_neighbour
    out[6] = y[b + L.PHI] * sa
    out[7] = y[b + L.THETA] * sa
    out[8] = (y[b + L.PSI] - ref[L.R_PSI]) * sa
    out[18] = 1.0


@kernel(inline="always")
def measured_formation_input(meas, block, i, n, ref, inv_scale_pos, out):
    """The formation input of quad i (out[15:18]) from its measured mean neighbour offset
    o_i = mean_j!=i (p_j - p_i) (meas[block + 3 i:], the sensors' relative channel) instead of
    the measured positions: mean_j (e_j - e_i) = mean_j (p_d,j - p_d,i) - o_i."""
    scale = inv_scale_pos / (n - 1)
    for a in range(3):
        total = 0.0
        for j in range(n):
            total += ref[j, L.R_POS + a]
        desired = (total - n * ref[i, L.R_POS + a]) * scale
        out[15 + a] = desired - meas[block + 3 * i + a] * inv_scale_pos


@kernel(forceinline=True)
def hidden_preactivation(H_i, varpi, out):
    """H^T varpi of one quad (eq. 23 before the activation); H_i is (n, h), out (h,).

    Four hidden units at a time in vector registers (``quadpayload.core.simd``), all n input rows
    accumulated before one store, in two chains to halve the FMA latency; the h % 4 tail in
    scalar code. A plain loop over rows, which LLVM vectorises itself, is slower at h = 20: its
    alias checks and remainder dispatch per row cost more than the arithmetic.
    """
    h = out.shape[0]
    for jb in range(0, h - 3, 4):
        even = mul4(load4(H_i[0], jb), varpi[0])
        odd = zeros4()
        for m in range(1, N_IN - 1, 2):
            odd = fma4(load4(H_i[m], jb), varpi[m], odd)
            even = fma4(load4(H_i[m + 1], jb), varpi[m + 1], even)
        if N_IN % 2 == 0:
            odd = fma4(load4(H_i[N_IN - 1], jb), varpi[N_IN - 1], odd)
        store4(out, jb, add4(even, odd))
    for j in range(h - h % 4, h):
        acc = 0.0
        for m in range(N_IN):
            acc += H_i[m, j] * varpi[m]
        out[j] = acc


@kernel(forceinline=True)
def activate(z):
    """sigma = tanh(z) in place, over the hidden units of all quads at once: one long loop
    vectorises better than N short ones of h units each."""
    for j in range(z.shape[0]):
        z[j] = tanh(z[j])


@kernel(inline="always")
def _output_block(theta, w_at, rate, r_at, sg, drive, leak, acc):
    """Four hidden units of one output: the weight rates ``drive sigma + leak w`` stored, the
    dot-product accumulator ``acc + w sigma`` returned."""
    w = load4(theta, w_at)
    store4(rate, r_at, fma4(w, leak, mul4(sg, drive)))
    return fma4(w, sg, acc)


@kernel(forceinline=True)
def outputs_and_rates(theta, off, sigma, s, adapt, f_hat, rate, rate_off):
    """Network outputs (eq. 24) and weight rates (eq. 27 with R14) of one quad, in one pass.

    ``f_hat_k = theta_hat_k^T sigma`` and
    ``d theta_hat_k / dt = gamma (sign a_k s_c(k) sigma - k_n theta_hat_k)``, with theta_hat_k at
    ``theta[off + k*h : off + (k+1)*h]`` and its rate at ``rate[rate_off + k*h : ...]``.
    ``adapt = (gamma, k_n, sign, a11, a21, a23, a31, a33, a41)``, a small tuple: this function
    is called, not inlined, and its arguments are copied. ``sign``: -1 is the
    Lyapunov-consistent law (e = desired - actual makes f enter s' with a minus sign); +1 is
    the printed law, which diverges within about a second.

    One pass over sigma in blocks of four hidden units, the six outputs unrolled: sigma is
    loaded once per block and the six dot products stay in registers, where one vectorised
    loop per output would load sigma six times.
    """
    h = sigma.shape[0]
    gamma, k_n, sign, a11, a21, a23, a31, a33, a41 = adapt
    leak = -gamma * k_n
    g = gamma * sign
    # output k is trained by the surface that contains it, through its coefficient (R12)
    d0 = g * a11 * s[0]
    d1 = g * a21 * s[1]
    d2 = g * a23 * s[1]
    d3 = g * a31 * s[2]
    d4 = g * a33 * s[2]
    d5 = g * a41 * s[3]
    a0, a1, a2, a3, a4, a5 = zeros4(), zeros4(), zeros4(), zeros4(), zeros4(), zeros4()
    for jb in range(0, h - 3, 4):
        sg = load4(sigma, jb)
        w_at = off + jb
        r_at = rate_off + jb
        a0 = _output_block(theta, w_at, rate, r_at, sg, d0, leak, a0)
        a1 = _output_block(theta, w_at + h, rate, r_at + h, sg, d1, leak, a1)
        a2 = _output_block(theta, w_at + 2 * h, rate, r_at + 2 * h, sg, d2, leak, a2)
        a3 = _output_block(theta, w_at + 3 * h, rate, r_at + 3 * h, sg, d3, leak, a3)
        a4 = _output_block(theta, w_at + 4 * h, rate, r_at + 4 * h, sg, d4, leak, a4)
        a5 = _output_block(theta, w_at + 5 * h, rate, r_at + 5 * h, sg, d5, leak, a5)
    f_hat[0] = hsum4(a0)
    f_hat[1] = hsum4(a1)
    f_hat[2] = hsum4(a2)
    f_hat[3] = hsum4(a3)
    f_hat[4] = hsum4(a4)
    f_hat[5] = hsum4(a5)
    drives = (d0, d1, d2, d3, d4, d5)
    for j in range(h - h % 4, h):
        for k in range(N_OUT):
            w_kj = theta[off + k * h + j]
            f_hat[k] += w_kj * sigma[j]
            rate[rate_off + k * h + j] = drives[k] * sigma[j] + leak * w_kj


def rbf_centres(n_quads: int, hidden_units: int) -> np.ndarray:
    """Centres of the Gaussian radial-basis network (``network.basis: rbf``), shaped like H.

    Unit j is centred at ``c_j = -1 + 2 j / (h - 1)`` on every scaled input (the evenly spaced
    grid of the adaptive neural control literature, e.g. J. Liu, *Radial Basis Function
    Neural Network Control for Mechanical Systems*, Springer 2013, ch. 3), the bias input
    excluded (its row is zero), the same for every quad.
    """
    h = hidden_units
    grid = np.zeros(h) if h == 1 else np.linspace(-1.0, 1.0, h)
    c = np.zeros((n_quads, N_IN, h))
    c[:, :N_IN - 1, :] = grid
    return c


@kernel(inline="always")
def rbf_activate(sigma, varpi, centre_norm2, inv_two_width2):
    """Gaussian activations ``exp(-||varpi - c_j||^2 / (2 b^2))`` of one quad in place, from
    ``sigma_j = c_j^T varpi`` (hidden_preactivation with the centres as H) and the norms:
    ``||varpi - c_j||^2 = ||varpi||^2 - 2 c_j^T varpi + ||c_j||^2`` (bias input excluded)."""
    v2 = 0.0
    for m in range(N_IN - 1):
        v2 += varpi[m] * varpi[m]
    for j in range(sigma.shape[0]):
        d2 = max(v2 - 2.0 * sigma[j] + centre_norm2[j], 0.0)
        sigma[j] = np.exp(-d2 * inv_two_width2)
