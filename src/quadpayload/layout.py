"""Index layout of the flat arrays that the compiled kernels read.

The Python layer (``assemble``) builds these arrays once from the validated scenario; the kernels
never see a Python object. Every index is a module-level integer, which numba folds into a
compile-time constant.

State vector ``y`` (SPEC conventions)::

    y[12*i : 12*i + 12]   quad i (0-based; quad 0 is the paper's leader, i = 1)
                          [x, y, z, phi, theta, psi, xdot, ydot, zdot, phidot, thetadot, psidot]
    y[12*N : 12*N + 6]    payload [x, y, z, xdot, ydot, zdot]      (cable plant P2 only)
    y[off_theta : ]       network weights theta_hat, quad i, output k, hidden unit j at
                          off_theta + (6*i + k)*h + j              (NSMC only)

World frame: x, y horizontal, z up, gravity along -z. Angles are ZYX Euler angles (roll phi,
pitch theta, yaw psi) in rad.
"""

from collections import namedtuple

# --- bundles passed to the kernels ------------------------------------------------------------
# Model: everything constant during a run. qp/qn: plant's and controller's quadrotor parameters
# (QP_*); sy: system (SY_*); cp: controller (CP_*); traj: leader trajectory (TR_*); offsets:
# (N, 2) formation offsets from the leader [m]; beta_cs: (N, 2) cos, sin of the azimuths;
# H: (N, N_IN, h) fixed hidden weights of the NSMC (shape (N, N_IN, 1) of zeros otherwise).
Model = namedtuple("Model", ["qp", "qn", "sy", "cp", "traj", "offsets", "beta_cs", "H"])
# Work: preallocated scratch arrays, so the hot loop never allocates (see engine.make_work).
Work = namedtuple("Work", ["ref", "u", "fext", "tension", "pay_force", "e_pos", "e_vel",
                           "e_sum", "s", "brk", "fmodel", "gmodel", "varpi", "sigma",
                           "col_a", "col_b", "col_c", "u_scratch", "rate_scratch", "dense",
                           "dense_rhs", "trig"])

# --- quad state (per quad) -------------------------------------------------------------------
NX = 12
X, Y, Z, PHI, THETA, PSI, XD, YD, ZD, PHID, THETAD, PSID = range(12)
STATE_NAMES = ("x", "y", "z", "phi", "theta", "psi",
               "xdot", "ydot", "zdot", "phidot", "thetadot", "psidot")
NPAY = 6  # payload states

# --- quadrotor parameters (one vector for the plant, one for the controller's nominal model) --
QP_M = 0        # mass [kg]
QP_G = 1        # gravity [m/s^2]
QP_JR = 2       # rotor inertia [N s^2/rad]
QP_ARM = 3      # arm length l [m]
QP_IX = 4       # inertia [N s^2/rad]
QP_IY = 5
QP_IZ = 6
QP_K1 = 7       # translational drag [N s/m] (K1..K3)
QP_K2 = 8
QP_K3 = 9
QP_K4 = 10      # rotational drag [N s/rad] (K4, K5 multiplied by l in eq. 1; K6 not)
QP_K5 = 11
QP_K6 = 12
QP_B = 13       # lift coefficient b [N s^2]
QP_D = 14       # force-to-moment factor d
QP_SY = 15      # R2: sign of the sin(phi)cos(psi) term in y-acceleration (-1 rotation, +1 printed)
QP_OMEGA = 16   # R3: 0 -> Omega_r = 0, 1 -> Omega_r from rotor speeds
QP_INV_M = 17   # derived: 1/m, 1/I_x, 1/I_y, 1/I_z (the hot path multiplies, never divides)
QP_INV_IX = 18
QP_INV_IY = 19
QP_INV_IZ = 20
NQP = 21

# --- system (formation, payload, interconnection) ---------------------------------------------
SY_N = 0          # number of quads
SY_L = 1          # cable length [m]
SY_ALPHA = 2      # design cable angle alpha^d from the vertical [rad]
SY_ML = 3         # payload mass [kg]
SY_PLANT = 4      # 0 = paper (P1, eq. 8), 1 = cable (P2)
SY_FX_SRC = 5     # R5: input (0-based: 1 = u2, 2 = u3) whose neighbours' values form F_x of eq. 8
SY_KC = 6         # cable stiffness [N/m]
SY_CC = 7         # cable damping [N s/m]
SY_DRAG = 8       # payload linear air drag [N s/m]
SY_GROUND = 9     # 1 = payload ground contact at z = 0
SY_KG = 10        # ground stiffness [N/m]
SY_CG = 11        # ground damping [N s/m]
SY_MUG = 12       # ground viscous friction [N s/m] (horizontal, while in contact)
SY_G = 13         # gravity for the payload [m/s^2]
SY_FY_SRC = 14    # R5: the same for F_y
SY_SIN_ALPHA = 15  # derived: sin(alpha^d)
NSY = 16

PLANT_PAPER = 0
PLANT_CABLE = 1

# --- controller -------------------------------------------------------------------------------
CP_KIND = 0
CP_PAIRING = 1    # R7: 0 = standard (s2 <-> y, phi, u2; s3 <-> x, theta, u3), 1 = paper
CP_A = 2          # a11..a14, a21..a24, a31..a34, a41..a44 at CP_A + 4*(k-1) + (j-1)
CP_ETA = 18       # eta_1..eta_4
CP_EPS = 22       # epsilon_1..epsilon_4
CP_SWITCH = 26    # 0 sign, 1 sat, 2 tanh
CP_KAPPA = 27
CP_GAMMA = 28     # adaptation gain
CP_KN = 29        # sigma-modification leakage k_n
CP_ADAPT_SIGN = 30  # R14: -1 Lyapunov-consistent (default), +1 printed
CP_R13 = 31       # R13: 0 input gains restored, 1 printed (26)
CP_H = 32         # hidden units h
CP_NIN = 33       # network inputs n
CP_INV_SCALE_POS = 34  # derived: 1 / input scale [1/m], [s/m], [1/rad], [s/rad]
CP_INV_SCALE_VEL = 35  # (the hot path multiplies, never divides)
CP_INV_SCALE_ANG = 36
CP_INV_SCALE_RATE = 37
NCP = 38

CTRL_NONE = 0
CTRL_SMC_KNOWN = 2
CTRL_SMC_UNKNOWN = 3
CTRL_NSMC = 4
CONTROLLER_KINDS = {"none": CTRL_NONE, "smc_known": CTRL_SMC_KNOWN,
                    "smc_unknown": CTRL_SMC_UNKNOWN, "nsmc": CTRL_NSMC}
SWITCHING = {"sign": 0, "sat": 1, "tanh": 2}

N_OUT = 6          # network outputs f1..f6
N_IN = 19          # network inputs (R12), see controllers.network.network_inputs

# --- reference (leader trajectory) ------------------------------------------------------------
TR_KIND = 0
TR_YAW = 1
TR_YAW_RATE = 2
TR_P = 3           # kind-specific parameters start here
TRAJ_HOVER = 0     # P: x, y, z
TRAJ_RAMP = 1      # P: x0, y0, z0, vx, vy, vz
TRAJ_CIRCLE = 2    # P: cx, cy, z, radius, omega, phase
TRAJ_WAYPOINTS = 3  # P: count, then rows (t, x, y, z, yaw)
TRAJECTORY_KINDS = {"hover": TRAJ_HOVER, "ramp": TRAJ_RAMP, "circle": TRAJ_CIRCLE,
                    "waypoints": TRAJ_WAYPOINTS}

# reference row per quad
NREF = 12
R_POS = 0      # desired position (3)
R_VEL = 3      # desired velocity (3)
R_ACC = 6      # desired acceleration (3)
R_PSI = 9      # desired yaw, its rate and acceleration
R_PSID = 10
R_PSIDD = 11

# --- diagnostics row per quad (logged) --------------------------------------------------------
D_U = 0        # u1..u4
D_S = 4        # s1..s4
D_LUMP_TRUE = 8    # lumped true dynamics seen by s1..s4 (a11 f1, a21 f2 + a23 f3, ...)
D_LUMP_MODEL = 12  # the controller's model of the same lumped terms
D_F_TRUE = 16      # true f1..f6 (surface order)
D_F_MODEL = 22     # controller's f1..f6 (nominal, true, or network estimate)
D_THNORM = 28      # ||theta_hat_k||, k = 1..6
D_TENSION = 34     # cable tension [N] (cable plant), 0 otherwise
D_VSURF = 35       # V of eq. 16: sum s_k^2 / 2
D_VWEIGHT = 36     # sum ||theta_hat_k||^2 / (2 gamma)
NDIAG = 37

# --- run status ---------------------------------------------------------------------------------
ST_COMPLETED = 0
ST_NONFINITE = 1
ST_ATTITUDE = 2
ST_POSITION = 3
STATUS_NAMES = {ST_COMPLETED: "completed", ST_NONFINITE: "diverged: non-finite state",
                ST_ATTITUDE: "diverged: attitude beyond 1.5 rad",
                ST_POSITION: "diverged: position beyond 1 km"}
ATTITUDE_LIMIT = 1.5
POSITION_LIMIT = 1000.0
