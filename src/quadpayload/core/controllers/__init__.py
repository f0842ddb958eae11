"""Controllers, one module each: SMC with known dynamics (smc_known.py, eq. 15), SMC with unknown
dynamics (smc_unknown.py, eq. 19 + eq. 37), the neuro-sliding-mode controller (nsmc.py and its
network, network.py, eqs. 23-27), cooperative geometric control of the payload (geometric.py),
a cascaded PID (pid.py) and no control (passive.py). The first three are built on the sliding
surfaces of eqs. 12-13 (surfaces.py, surface_gains.py) with the resolutions of docs/errata.md
and the extensions of tracking.py (tilt feed-forward, integral surfaces, super-twisting);
attitude.py holds the attitude loop the geometric controller and the PID share."""
