"""The paper's controllers (section 3): SMC with known dynamics (eq. 15), SMC with unknown
dynamics (eq. 19 + eq. 37) and the neuro-sliding-mode controller (eqs. 23-27), all built on the
sliding surfaces of eqs. 12-13 with the resolutions of SPEC §5-7."""
