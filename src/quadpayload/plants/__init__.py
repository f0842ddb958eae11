"""Plants: the quadrotor of eq. 1 and the two interconnections (P1 paper, P2 cable)."""
