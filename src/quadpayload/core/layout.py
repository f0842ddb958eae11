"""Index layout shared by every stage: the quad state, the reference row, the run status.

The parameters and scratch arrays of each part are its own named tuples (stages.py); what is
here is the part of the layout that every plant, controller and the engine agree on. Every index
is a module-level integer, which numba folds into a compile-time constant.

Closed-loop state vector ``y`` (docs/conventions.md)::

    y[12*i : 12*i + 12]   quad i (0-based; quad 0 is the paper's leader, i = 1)
                          [x, y, z, phi, theta, psi, xdot, ydot, zdot, phidot, thetadot, psidot]
    y[12*N : n_plant]     the plant's further states (cable plant P2: payload
                          [x, y, z, xdot, ydot, zdot]; rigid plant: those, then the payload's
                          unit quaternion [q_w, q_x, q_y, q_z], body to world, and its angular
                          velocity in the body frame [Omega_x, Omega_y, Omega_z])
    y[n_plant : n_plant + n_z]    the controller's own states (NSMC: network weights theta_hat)
    y[n_plant + n_z : ]           the actuators' own states (rotors: 4 rotor forces per quad)

World frame: x, y horizontal, z up, gravity along -z. Angles are ZYX Euler angles (roll phi,
pitch theta, yaw psi) in rad.
"""

# --- quad state (per quad) -------------------------------------------------------------------
NX = 12
X, Y, Z, PHI, THETA, PSI, XD, YD, ZD, PHID, THETAD, PSID = range(12)
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi",
               "xdot", "ydot", "zdot", "phidot", "thetadot", "psidot")
NPAY = 6  # payload states: position and velocity (every plant with a payload)
NPAY_RIGID = 13     # a rigid payload's: those, its quaternion and body angular velocity
P_QUAT = 6          # offsets in the rigid payload's block
P_OMEGA = 10

# --- reference ----------------------------------------------------------------------------------
# one row per quad, then one for the payload (stages.Reference)
NREF = 12
R_POS = 0      # desired position (3)
R_VEL = 3      # desired velocity (3)
R_ACC = 6      # desired acceleration (3)
R_PSI = 9      # desired yaw, its rate and acceleration
R_PSID = 10
R_PSIDD = 11

# --- run status ---------------------------------------------------------------------------------
ST_COMPLETED = 0
ST_NONFINITE = 1
ST_ATTITUDE = 2
ST_POSITION = 3
ST_OVERFLOW = 4    # a logged quantity (not a state) overflowed to inf or NaN
STATUS_NAMES = {ST_COMPLETED: "completed", ST_NONFINITE: "diverged: non-finite state",
                ST_ATTITUDE: "diverged: attitude beyond 1.5 rad",
                ST_POSITION: "diverged: position beyond 1 km",
                ST_OVERFLOW: "diverged: a logged quantity overflowed"}
ATTITUDE_LIMIT = 1.5
POSITION_LIMIT = 1000.0
