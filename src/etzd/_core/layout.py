"""Array layouts and status codes shared by the compiled kernels, named in one place.

Every flat array that one kernel writes and another reads has its offsets here:

* ``model`` -- the platform (built by :class:`etzd.StewartPlatform`, read by every kernel);
* ``sig`` -- the signals of one sample that the trigger and the actuator see;
* ``out`` -- a plant's output (pose, twist, leg lengths);
* ``rec`` -- the per-sample record the loop writes (one row per sample), and ``flags`` beside it;
* the parameters of the built-in actuator and plants.

The platform ``model`` vector:

==========  ======================================================
``0:18``    base joints ``a_i`` (row-major 6x3, base frame {O1}), m
``18:36``   platform joints ``b'_i`` (row-major 6x3, frame {O2}), m
``36:39``   home position of the platform centre ``c_home``, m
``39:45``   minimum leg lengths, m
``45:51``   maximum leg lengths, m
``51``      forward-kinematics tolerance on the Newton step, m / rad
``52``      forward-kinematics iteration limit
==========  ======================================================
"""

from __future__ import annotations

# Jacobian kinds (eq. 9 as printed; the exact derivative of the leg lengths).
KIND_PAPER = 0
KIND_EXACT = 1

# The platform model vector.
OFF_A, OFF_B, OFF_C, OFF_LMIN, OFF_LMAX = 0, 18, 36, 39, 45
OFF_TOL, OFF_MAXIT = 51, 52
MODEL_SIZE = 53

# Outcome of the workspace check of a path (``workspace.check_path``), in the order the checks run.
CHECK_OK = 0
CHECK_STROKE = 1  # a leg length outside [min_leg_length, max_leg_length]; value = the length
CHECK_SINGULAR = 2  # gimbal lock (|cos theta| < GIMBAL_COS); value = inf
CHECK_SPEED = 3  # a feed-forward leg speed above the limit; value = the signed speed
# ``|cos theta|`` below this is treated as Euler-angle gimbal lock, whatever the Jacobian says.
GIMBAL_COS = 1e-6

# Forward kinematics: the iteration count on success, or one of these.
FK_NOT_CONVERGED = -1
FK_SINGULAR = -2

# ``sig``: what the trigger and the actuator see at sample k (all float64).
SIG_E = 0  # e = r_d - r_m (6)
SIG_E_DOT = 6  # e_dot = r_d_dot - measured twist (6)
SIG_POSE = 12  # measured pose r_m (6)
SIG_TWIST = 18  # measured twist (6)
SIG_U_HELD = 24  # the last transmitted command, held since the last update (6; zero before the first)
SIG_U_NEW = 30  # the command of the control law at this sample (6; see the trigger's ``needs_command``)
SIG_LENGTHS = 36  # leg lengths reported by the plant (6)
SIG_POSE_D = 42  # r_d (6)
SIG_TWIST_D = 48  # r_d_dot (6)
SIG_T = 54  # t_k, s
SIG_TAU = 55  # control period, s
SIG_SINCE = 56  # samples since the last update (k before the first)
SIG_INTEGRAL = 57  # the law's integral of the error, z_k = z_(k-1) + tau e_k (6; zero without integral action)
SIG_BELIEVED = 63  # leg velocities the sender believes the hold applies over [t_k, t_k + tau), written by a hold
#                    that reports them (the period-mean feed-forward; zero otherwise), read at k + 1 (6)
SIG_LAMBDA = 69  # the law's lambda, 1/s
SIG_SIZE = 70

# ``out``: a plant's output at the state it has just reached.
OUT_POSE = 0  # true pose (6)
OUT_TWIST = 6  # pose rate produced by the applied input at that state (6)
OUT_LENGTHS = 12  # leg lengths (6)
OUT_SIZE = 18

# ``rec``: one row per sample, written by the loop.
REC_POSE = 0  # true pose at t_k (6)
REC_POSE_M = 6  # measured pose (6)
REC_U = 12  # transmitted command held over [t_k, t_k + tau) (6)
REC_U_APPLIED = 18  # what the actuator applied over that period (6)
REC_LENGTHS = 24  # leg lengths at t_k (6)
REC_J = 30  # the trigger's value
REC_SIZE = 31

# ``flags``: bits per sample.
FLAG_UPDATED = 1  # the command was recomputed and transmitted at t_k
FLAG_SPEED = 2  # the actuator saturated a leg speed
FLAG_STROKE = 4  # the actuator stopped a leg at its stroke limit

# The loop's tuple arguments (``run_loop(trigger, actuator, plant, estimator, stage, path, setup, record)``).
# ``stage``: the parameters and state of each stage.
STAGE_TRIGGER_PARAMS, STAGE_TRIGGER_STATE = 0, 1
STAGE_ACTUATOR_PARAMS, STAGE_ACTUATOR_STATE = 2, 3
STAGE_PLANT_PARAMS, STAGE_PLANT_STATE = 4, 5
STAGE_ESTIMATOR_PARAMS, STAGE_ESTIMATOR_STATE = 6, 7
# ``path``: the desired pose and twist at t_k, (N, 6); the sensor's noise, (N, NOISE_SIZE); all read-only.
PATH_POSE, PATH_TWIST, PATH_NOISE = 0, 1, 2
# ``setup``: the platform model, the law (LAW_*), the plant's output at t_0 (OUT_*), the options (OPT_*, int64).
SETUP_MODEL, SETUP_LAW, SETUP_OUT0, SETUP_OPTIONS = 0, 1, 2, 3
# ``record``: what the loop writes: rec (N, REC_SIZE), flags (N,) and status [code, step] (int64).
RECORD_REC, RECORD_FLAGS, RECORD_STATUS = 0, 1, 2

# ``options`` of the loop (int64).
OPT_TWIST = 0  # how the twist is measured: one of TWIST_*
OPT_NEEDS_U_NEW = 1  # compute the law's command at every sample, before the trigger
OPT_MIN_INTERVAL = 2  # at least this many samples between updates (1: none)
OPT_MAX_INTERVAL = 3  # an update at least every this many samples (0: none)
OPT_LEG_NOISE = 4  # measured pose by forward kinematics of the noisy leg lengths
OPT_TRIGGER_NEW = 5  # the trigger sees the twist of the command just computed, not of the held one
OPT_ESTIMATOR = 6  # call the estimator stage after the measurement (0: the measurement is the estimate)
OPT_PLANT_FACTORS = 7  # the plant's state keeps A(r) as the built-in kinematic plants do, on the law's platform
OPT_SIZE = 8

# Measured twist (``options[OPT_TWIST]``): what the applied input produces at the plant's state; the
# backward difference of the measured poses; that difference through a first-order low-pass filter
# ``v_k = v_(k-1) + alpha (d_k - v_(k-1))`` with ``alpha = law[LAW_TWIST_ALPHA]``.
TWIST_IDEAL = 0
TWIST_DIFFERENCE = 1
TWIST_FILTERED = 2

# ``law``: the control law's parameters.
LAW_LAMBDA = 0
LAW_KIND = 1
LAW_TAU = 2
LAW_TWIST_ALPHA = 3  # gain of the twist filter (TWIST_FILTERED), tau / (time constant + tau)
LAW_LAMBDA_I = 4  # integral gain lambda_I of the integration-enhanced law, 1/s^2 (0: the plain law)
LAW_SIZE = 5

# Parameters of the built-in holds: speed limit, stroke limits, the channel (delay in samples, loss
# probability, seed), then (feedforward only) the leg-space feed-forward l_dot_d, N rows of 6.
ACT_MAX_SPEED = 0
ACT_LMIN = 1
ACT_LMAX = 7
ACT_DELAY = 13
ACT_LOSS = 14
ACT_SEED = 15
ACT_SIZE = 16
ACT_FF = ACT_SIZE
# State of the built-in holds: what the receiver holds (zoh: u; foh: u, rate; feedforward: c),
# the time its packet arrived, the sender's last update and its time (foh), the packet being sent,
# then the delay line: ``delay`` slots of [occupied, packet (12)].
AST_RX = 0
AST_RX_T = 12
AST_TX_PREV = 13
AST_TX_T = 19
AST_TX_HAVE = 20
AST_PACKET = 21
AST_LINE = 33
AST_SLOT = 13

# Parameters of the period-mean feed-forward holds (``etzd.feedforward``, kernel ``_core/feedforward.py``):
# the built-in holds' ACT_*, whether the correction's proportional part decays, the controller's platform
# model, then MFF_ROW floats per sample: the path's leg rates l_dot_d(t_k), the period's mean leg rate
# (l_d(t_(k+1)) - l_d(t_k)) / tau and the leg lengths l_d(t_k), all of the controller's geometry.
MFF_DECAY = ACT_SIZE
MFF_MODEL = ACT_SIZE + 1
MFF_ROWS = MFF_MODEL + MODEL_SIZE
MFF_ROW = 18
MFF_TANGENT, MFF_MEAN, MFF_LEGS = 0, 6, 12
# Their state: the built-in holds' AST_* and delay line (packets of 12: the held part, the decaying
# part), then from AST_LINE + delay * AST_SLOT: the decay factor of the part received and of the part
# the sender believes received, scratch for the inverse kinematics (R 9, leg vectors 18, lengths 6,
# Jacobian 36), the packet the sender believes the legs hold (12), and the sender's own delay line of
# every packet it sent (``delay`` slots of AST_SLOT: the channel's without the loss).
MST_RX_DECAY = 0
MST_TX_DECAY = 1
MST_R = 2
MST_LV = 11
MST_LENS = 29
MST_A = 35
MST_TX_HELD = 71
MST_TX_LINE = 83

# Parameters of the built-in "kalman" estimator: the gain on the pose, the gain on the bias (per
# sample, on tau d), the leg speed limit, whether the hold adds the feed-forward, the pose change
# that refactors A (0: the exact A(r_hat) at every sample), the Jacobian kind, the control period,
# whether a measured twist is replaced by the estimator's, then the path's leg rates
# l_dot_d = A(r_d) r_d_dot, N rows of 6.
EST_GAIN = 0
EST_BIAS_GAIN = 1
EST_MAX_SPEED = 2
EST_HAS_FF = 3
EST_REFRESH = 4
EST_KIND = 5
EST_TAU = 6
EST_TWIST = 7
EST_SIZE = 8
# EST_HAS_FF: 0 the held command only, 1 plus the feed-forward hold's l_dot_d change since the last
# update, 2 the velocities the hold reports in sig[SIG_BELIEVED] at the previous sample.
EST_FF_NONE, EST_FF_PATH, EST_FF_REPORTED = 0, 1, 2
EST_FF = EST_SIZE
# State of the "kalman" estimator: the estimate r_hat, the bias d_hat (pose units per s), the pose
# A's factors belong to, the path's twist of the last sample, then scratch (6, 6, 6) as the plants'
# (LU factors in slot 3).
ESS_POSE = 0
ESS_BIAS = 6
ESS_FACTORED = 12
ESS_TWIST_D = 18
ESS_WORK = 24
ESS_SIZE = 24 + 216

# ``noise``: the sensor's per-sample noise, (N, NOISE_SIZE): on the pose, on the leg lengths.
NOISE_POSE = 0
NOISE_LEGS = 6
NOISE_SIZE = 12

# Parameters of the built-in plants: the model vector, then the Jacobian kind of the "pose" plant.
PLANT_KIND = MODEL_SIZE
PLANT_PARAMS_SIZE = MODEL_SIZE + 1
# State of the built-in plants: pose, leg lengths, then scratch (6, 6, 6) holding cached LU factors.
PST_POSE = 0
PST_LENGTHS = 6
PST_WORK = 12
PST_SIZE = 12 + 216

# The adaptive plant "pose-rk45" (``_core/ivp.py``): params ``[model..., kind, rtol, atol]``; state
# the kinematic plants' ``PST_*``, then the Dormand-Prince stages K (7 rows of 6), the trial state
# (6), the stage state (6) and, since the run began, the accepted steps, the rejected steps and the
# right-hand-side evaluations (what a report counts, not what the integrator reads).
IVP_RTOL = PLANT_PARAMS_SIZE
IVP_ATOL = PLANT_PARAMS_SIZE + 1
IVP_PARAMS_SIZE = PLANT_PARAMS_SIZE + 2
IVP_K = PST_SIZE
IVP_Y_NEW = IVP_K + 42
IVP_Y_STAGE = IVP_Y_NEW + 6
IVP_STEPS = IVP_Y_STAGE + 6
IVP_REJECTED = IVP_STEPS + 1
IVP_NFEV = IVP_STEPS + 2
IVP_STATE_SIZE = IVP_STEPS + 3

# ``ctx`` of the continuous-time simulation (``etzd.continuous``, kernels in ``_core/ivp.py``): the
# model, the plant (CT_PLANT_*), the law's Jacobian kind, the kind of the twist A^-1 u (the pose
# plant's: the run's; the legs': exact), lambda, whether the law runs inside the right-hand side
# (continuous ZD), the held input, the forward-kinematics warm start (legs), the status of the last
# kernel call (a ``STATUS_*`` code, which the Python side turns into an error) and the period.  The
# trigger is the run's own kernel, called with a ``sig`` vector (``ivp.trigger_value``).
CT_PLANT_POSE = 0
CT_PLANT_LEGS = 1
CT_PLANT = MODEL_SIZE
CT_KIND = MODEL_SIZE + 1
CT_TWIST_KIND = MODEL_SIZE + 2
CT_LAMBDA = MODEL_SIZE + 3
CT_LAW = MODEL_SIZE + 4
CT_U = MODEL_SIZE + 5
CT_GUESS = CT_U + 6
CT_STATUS = CT_GUESS + 6
CT_TAU = CT_STATUS + 1  # the control period, s (the trigger's k = floor(t / tau) and sig's tau)
CT_SIZE = CT_TAU + 1
# The desired path between samples (``ivp.desired_into``): rows ``[t_j, r_d(t_j) (6), r_d_dot(t_j) (6)]``.
GRID_T = 0
GRID_POSE = 1
GRID_TWIST = 7
GRID_SIZE = 13

# Status codes: 0 is success; the loop stops at the first other code and reports it.  A plant registers
# its own from 32 on (etzd.stages.register_status; the MuJoCo plant's engine failures are 32-34).
STATUS_OK = 0
STATUS_SINGULAR = 1
STATUS_STROKE = 2
STATUS_FK = 3
STATUS_NONFINITE = 4
STATUS_TRIGGER = 5
STATUS_ACTUATOR = 6
STATUS_PLANT = 7

STATUS_MESSAGES = {
    STATUS_SINGULAR: "the Jacobian became singular",
    STATUS_STROKE: "a leg left its stroke",
    STATUS_FK: "forward kinematics did not converge",
    STATUS_NONFINITE: "the state or the command became non-finite",
    STATUS_TRIGGER: "the trigger returned a non-finite value",
    STATUS_ACTUATOR: "the actuator reported a failure",
    STATUS_PLANT: "the plant reported a failure",
}
