"""The closed loop compiled with numba: the same algorithm as :func:`ivdc_bench.simulation.simulate`.

:func:`simulate_numba` is a drop-in for the numpy reference (``Settings.engine = "numba"``, and
the default ``"auto"`` when numba is installed). It runs exactly the step of the reference, in
the same order (see :mod:`ivdc_bench.simulation`): handwheel, ECU with zero-order hold between
controller periods, AFS rate-then-angle limit, brake first-order lag (exact discretisation),
drive torque, the plant's right-hand side, the linearly implicit Euler step (implicit diagonal
for the wheel spins), outcome bookkeeping (diverged / spin-out by side slip or heading / abort),
freezing of stopped runs, and recording every ``every`` steps. It records the same signals
(:data:`ivdc_bench.simulation.SIGNALS`) and returns the same
:class:`ivdc_bench.simulation.Response`.

Results are the reference's, bit for bit where numpy's float64 math is the C library's (this
machine; :func:`math_probe` tells), else to rounding (``tests/test_fast_loop.py``). Bit for bit
matters: the controlled closed loop chatters (sliding modes with ``tanh(50 s)``) and amplifies a
one-bit difference to visible differences within a second. So the kernels keep the reference's
order of floating-point operations, every per-run constant is computed in numpy by the
reference's own expression, numpy's SIMD tanh is reproduced exactly, and ``x ** p`` takes
numpy's fast paths.

How it differs from the reference, in execution only:

* the runs of a batch are independent, so the kernel loops run by run, each run step by step;
  a run that stops (abort, divergence) just ends its loop;
* constants the reference recomputes every step from the parameters alone (static axle loads,
  inverse mass matrix, understeer coefficient, friction bounds, ...) are computed once;
* the four tires are evaluated stage by stage and the controller's independent powers side by
  side, so that consecutive library calls are independent and overlap in the CPU;
* an observe-only run (its commands act on nothing) evaluates the ECU's outputs only when one
  of them will be recorded; its memory (side-slip estimate, integrals) advances every period;
* the handwheel is tabulated before each chunk of steps: ``batch.handwheel`` is called once with
  a column of times when that gives the bits of the per-step scalar calls the reference makes
  (checked), else once per step;
* the kernel is called in chunks of steps with its state passed in and out, so that
  ``progress(fraction)`` is called between chunks (only when a callback is given).

The scalar kernels below (tire, load transfer, 8-DOF right-hand side, controller step) are
compiled twins of the numpy functions they name, with the same thesis equation numbers.

Numba options: ``cache=True`` (compiled once per machine, into ``__pycache__``: about 20 s the
first time, then a load of well under a second), ``fastmath=False`` (no reassociation or FMA
contraction: the reference's rounding is kept), ``error_model="numpy"`` (a division by zero
gives inf/nan as in numpy, so a diverging run is a recorded outcome, not an exception). The
per-step kernels are compiled with ``_nrt=False``: they allocate nothing, and without reference
counting the arrays they are passed cost no atomic increments per call.
"""

from __future__ import annotations

import math
from typing import Callable, Optional

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from . import maneuvers
from . import simulation as sim
from . import vehicle as veh
from .controller import references as ref
from .load_transfer import static_axle_loads
from .units import DEG, G

_JIT = dict(cache=True, fastmath=False, error_model="numpy", nogil=True)

#: Work (runs x steps) per kernel call when a progress callback is given: about 0.1-0.2 s of
#: compute, so progress is reported a few times a second and the call overhead stays far
#: below 1 %. Never fewer than :data:`MIN_CHUNK_STEPS` steps per call.
CHUNK_WORK = 200_000
MIN_CHUNK_STEPS = 500

# ---------------------------------------------------------------------------------------------
# Per-run parameter rows. Vehicle (plant) columns:
(V_M, V_MSHS, V_MSGHS, V_MSHS_M, V_KROLL, V_CROLL,
 V_MI00, V_MI01, V_MI02, V_MI10, V_MI11, V_MI12, V_MI20, V_MI21, V_MI22,
 V_X0, V_X1, V_X2, V_X3, V_Y0, V_Y1, V_Y2, V_Y3,
 V_RADIUS, V_IW, V_FR, V_STEER_RATIO,
 # load transfer
 V_FZF, V_FZR, V_MH, V_TWO_WB, V_KF, V_ONE_M_KF, V_GEO_F, V_GEO_R, V_UNS, V_TRACK,
 # tire
 V_FZ0, V_KY_AMP, V_KY_DEN, V_CY, V_EY, V_PKX1, V_CX, V_EX, V_LSENS, V_FSCALE, V_UPY, V_UPX,
 # powertrain, brakes, road
 V_GAIN, V_MAX_TORQUE, V_MAX_POWER, V_FF_HALF, V_RF_HALF, V_BRAKE_ALPHA, V_MU, V_TARGET,
 V_ACT_AFS, V_ACT_DYC, N_VP) = range(60)

# Controller columns.
(C_LF, C_LR, C_WB, C_KU, C_LFM, C_SS_DEN, C_IZZ, C_STEER_RATIO,
 C_RWF_1, C_RWF_2, C_RWF_3, C_RWM_4, C_RWM_5,
 C_YAW_A, C_YAW_B, C_YAW_G1, C_YAW_G2, C_YAW_K1, C_YAW_K2, C_YAW_AG1, C_YAW_BG2, C_YAW_G1M1, C_YAW_2MG2,
 C_SS_HALF_A, C_SS_C, C_SS_G, C_SS_K, C_SS_B_SQRT2, C_NEG_M,
 C_DYC_A, C_DYC_B, C_DYC_G1, C_DYC_G2, C_DYC_K1, C_DYC_K2, C_DYC_AG1, C_DYC_BG2, C_DYC_G1M1, C_DYC_2MG2,
 C_W1, C_W2, C_HALF_B, C_DYC_THRESHOLD, C_MAX_BRAKE, C_RHO_OVERRIDE,
 C_YAW_BOUND_C, C_SS_BOUND, C_HALF_TRACK, C_UNDER, C_RADIUS, N_CP) = range(51)

# Settings (one row for the batch).
(S_DT, S_CTRL_DT, S_RATE_STEP, S_MAX_ANGLE, S_SPIN, S_HEADING, S_ABORT, N_SP) = range(8)
# Integer flags.
(F_SIGN_KIND, F_VARIABLE, F_ZERO_TARGET, F_HEADING_ON, F_TANH, N_FLAGS) = range(6)
SIGN_KINDS = {"exp": 0, "sat": 1, "sgn": 2}

# Kernel state of each run (float columns): plant state, ECU memory, actuators, last
# accelerations, event time, initial heading, and the held ECU output (zero-order hold).
(K_BETA_EST, K_YAW_ERR_INT, K_ITSM, K_BETA_DES_PREV, K_CORR_PREV) = range(12, 17)
K_CORR, K_BRAKE, K_AX, K_AY, K_EVENT_T, K_HEADING0, K_OUT = 17, 18, 22, 23, 24, 25, 26
# Held ECU output, in the order of ControllerOutput (brake command = 4 columns).
(O_AFS, O_BRAKE, O_R_DES, O_BETA_DES, O_BETA_EST, O_BETA_RATE_EST, O_CHI, O_RHO, O_S_YAW,
 O_S_B1, O_S_B2, O_M_AFS, O_M_DYC, O_DELTA_YAW, O_DELTA_B, O_DYC_ACTIVE, N_OUT) = (
    0, 1, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19)
N_KSTATE = K_OUT + N_OUT
# Integer status of each run.
(I_ALIVE, I_OUTCOME, I_N_VALID, N_ISTATE) = range(4)
OUTCOME_CODES = ("ok", "spin-out", "diverged")

# Recorded signals (after time_s), in the order of simulation.SIGNALS (checked at import).
_RECORDED = (
    "handwheel_rad", "road_wheel_rad", "afs_correction_rad", "afs_command_rad",
    "yaw_rate_rad_s", "yaw_rate_des_rad_s", "ay_mps2", "ax_mps2", "vx_mps", "vy_mps",
    "side_slip_rad", "side_slip_rate_rad_s", "side_slip_des_rad", "side_slip_est_rad",
    "side_slip_rate_est_rad_s", "chi", "rho", "s_yaw", "s_side_slip_afs", "s_side_slip_dyc",
    "m_afs_nm", "m_dyc_nm", "delta_yaw_rad", "delta_side_slip_rad", "dyc_active",
    "brake_lf_nm", "brake_rf_nm", "brake_lr_nm", "brake_rr_nm",
    "drive_torque_nm", "x_m", "y_m", "heading_rad", "roll_rad",
    "fz_lf_n", "fz_rf_n", "fz_lr_n", "fz_rr_n",
    "slip_angle_lf_rad", "slip_angle_rf_rad", "slip_angle_lr_rad", "slip_angle_rr_rad",
    "fy_lf_n", "fy_rf_n", "fy_lr_n", "fy_rr_n",
)
N_REC = len(_RECORDED)

# Derived quantities of the right-hand side (a compiled Derived).
(D_AX, D_AY, D_BETA, D_BETA_RATE, D_ALPHA, D_FZ, D_FY, N_DER) = (0, 1, 2, 3, 4, 8, 12, 16)


# ---------------------------------------------------------------------------------------------
# numpy's tanh, bit for bit. On CPUs with FMA (x86-64 AVX2/AVX-512, arm64, ppc64le, s390x)
# numpy >= 1.22 evaluates float64 tanh with its own SIMD kernel (converted from Intel SVML,
# numpy/_core/src/umath/loops_hyperbolic.dispatch.*: a minimax polynomial of degree 16 on 16
# subintervals of |x|, Horner with fused multiply-adds), which differs from the C library's
# tanh in the last bit for about a third of all arguments. The IVDC's sliding-mode laws chatter
# (sign substitute tanh(b s / 2) with b = 100): the controlled closed loop amplifies a one-bit
# difference to visible differences within a second. So the kernel evaluates tanh exactly as
# numpy does on this machine: :func:`math_probe` decides once per process which of the two
# numpy uses, by comparing on probe values.

@intrinsic
def _fma(typingctx, a, b, c):
    """Fused multiply-add ``a*b + c`` with one rounding (llvm.fma.f64)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, [d, d, d]), "llvm.fma.f64")
        return builder.call(fn, args)

    return sig, codegen


@intrinsic
def _float_bits(typingctx, x):
    """The IEEE-754 bits of a float64 as an int64."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


#: numpy's float64 tanh table: per subinterval of |x|, the offset B and the coefficients
#: c0..c16 of the polynomial in y = |x| - B (IEEE-754 bit patterns, as numpy stores them).
_TANH_LUT = np.array([
    [0x0000000000000000, 0x0000000000000000, 0x3ff0000000000000, 0xbbf0b3ea3fdfaa19, 0xbfd5555555555555, 0xbce6863ee44ed636,
     0x3fc1111111112ab5, 0xbda1ea19ddddb3b4, 0xbfaba1ba1990520b, 0xbe351ca7f096011f, 0x3f9664f94e6ac14e, 0xbea8c4c1fd7852fe,
     0xbf822404577aa9dd, 0xbefdd99a221ed573, 0x3f6e3be689423841, 0xbf2a1306713a4f3a, 0xbf55d7e76dc56871, 0x3f35e67ab76a26e7],
    [0x3fcc000000000000, 0x3fcb8fd0416a7c92, 0x3fee842ca3f08532, 0xbfca48aaeb53bc21, 0xbfd183afc292ba11, 0x3fc04dcd0476c75e,
     0x3fb5c19efdfc08ad, 0xbfb0b8df995ce4df, 0xbf96e37bba52f6fc, 0x3f9eaaf3320c3851, 0xbf94d3343bae39dd, 0xbfccce16b1046f13,
     0x403d8b07f7a82aa3, 0x4070593a3735bab4, 0xc0d263511f5baac1, 0xc1045e509116b066, 0x41528c38809c90c7, 0x41848ee0627d8206],
    [0x3fd4000000000000, 0x3fd35f98a0ea650e, 0x3fed11574af58f1b, 0xbfd19921f4329916, 0xbfcc1a4b039c9bfa, 0x3fc43d3449a80f08,
     0x3fa74c98dc34fbac, 0xbfb2955cf41e8164, 0x3ecff7df18455399, 0x3f9cf823fe761fc1, 0xbf7bc748e60df843, 0xbf81a16f224bb7b6,
     0xbf9f44ab92fbab0a, 0xbfccab654e44835e, 0x40169f73b15ebe5c, 0x4041fab9250984ce, 0xc076d57fb5190b02, 0xc0a216d618b489ec],
    [0x3fdc000000000000, 0x3fda5729ee488037, 0x3fea945b9c24e4f9, 0xbfd5e0f09bef8011, 0xbfc16e1e6d8d0be6, 0x3fc5c26f3699b7e7,
     0xbf790d6a8eff0a77, 0xbfaf9d05c309f7c6, 0x3f97362834d33a4e, 0x3f9022271754ff1f, 0xbf8c89372b43ba85, 0xbf62cbf00406bc09,
     0x3fb2eac604473d6a, 0x3fd13ed80037dbac, 0xc025c1dd41cd6cb5, 0xc0458d090ec3de95, 0x4085f09f888f8ada, 0x40a5b89107c8af4f],
    [0x3fe4000000000000, 0x3fe1bf47eabb8f95, 0x3fe6284c3374f815, 0xbfd893b59c35c882, 0xbf92426c751e48a2, 0x3fc1a686f6ab2533,
     0xbfac3c021789a786, 0xbf987d27ccff4291, 0x3f9e7f8380184b45, 0xbf731fe77c9c60af, 0xbf8129a092de747a, 0x3f75b29bb02cf69b,
     0x3f45f87d903aaac8, 0xbf6045b9076cc487, 0xbf58fd89fe05e0d1, 0xbf74949d60113d63, 0x3fa246332a2fcba5, 0x3fb69d8374520eda],
    [0x3fec000000000000, 0x3fe686650b8c2015, 0x3fe02500a09f8d6e, 0xbfd6ba7cb7576538, 0x3fb4f152b2bad124, 0x3faf203c316ce730,
     0xbfae2196b7326859, 0x3f8b2ca62572b098, 0x3f869543e7c420d4, 0xbf84a6046865ec7d, 0x3f60c85b4d538746, 0x3f607df0f9f90c17,
     0xbf5e104671036300, 0x3f2085ee7e8ac170, 0x3f73f7af01d5af7a, 0x3f7c9fd6200d0ade, 0xbfb29d851a896fcd, 0xbfbded519f981716],
    [0x3ff4000000000000, 0x3feb2523bb6b2dee, 0x3fd1f25131e3a8c0, 0xbfce7291743d7555, 0x3fbbba40cbef72be, 0xbf89c7a02788557c,
     0xbf93a7a011ff8c2a, 0x3f8f1cf6c7f5b00a, 0xbf7326bd4914222a, 0xbf4ca3f1f2b9192b, 0x3f5be9392199ec18, 0xbf4b852a6e0758d5,
     0x3f19bc98ddf0f340, 0x3f23524622610430, 0xbf1e40bdead17e6b, 0x3f02cd40e0ad0a9f, 0x3ed9065ae369b212, 0xbef02d288b5b3371],
    [0x3ffc000000000000, 0x3fee1fbf97e33527, 0x3fbd22ca1c24a139, 0xbfbb6d85a01efb80, 0x3fb01ba038be6a3d, 0xbf98157e26e0d541,
     0x3f6e4709c7e8430e, 0x3f60379811e43dd5, 0xbf5fc15b0a9d98fa, 0x3f4c77dee0afd227, 0xbf2a0c68a4489f10, 0xbf0078c63d1b8445,
     0x3f0d4304bc9246e8, 0xbeff12a6626911b4, 0x3ee224cd6c4513e5, 0xbe858ab8e019f311, 0xbeb8e1ba4c98a030, 0x3eb290981209c1a6],
    [0x4004000000000000, 0x3fef9258260a71c2, 0x3f9b3afe1fba5c76, 0xbf9addae58c7141a, 0x3f916df44871efc8, 0xbf807b55c1c7d278,
     0x3f67682afa611151, 0xbf4793826f78537e, 0x3f14cffcfa69fbb6, 0x3f04055bce68597a, 0xbf00462601dc2faa, 0x3eec12eadd55be7a,
     0xbed13c415f7b9d41, 0x3eab9008bca408af, 0xbe24b645e68eeaa3, 0xbe792fa6323b7cf8, 0x3e6ffd0766ad4016, 0xbe567e924bf5ff6e],
    [0x400c000000000000, 0x3feff112c63a9077, 0x3f6dd37d19b22b21, 0xbf6dc59376c7aa19, 0x3f63c6869dfc8870, 0xbf53a18d5843190f,
     0x3f3ef2ee77717cbf, 0xbf2405695e36240f, 0x3f057e48e5b79d10, 0xbee2bf0cb4a71647, 0x3eb7b6a219dea9f4, 0xbe6fa600f593181b,
     0xbe722b8d9720cdb0, 0x3e634df71865f620, 0xbe4abfebfb72bc83, 0x3e2df04d67876402, 0xbe0c63c29f505f5b, 0x3de3f7f7de6b0eb6],
    [0x4014000000000000, 0x3fefff419668df11, 0x3f27ccec13a9ef96, 0xbf27cc5e74677410, 0x3f1fb9aef915d828, 0xbf0fb6bbc89b1a5b,
     0x3ef95a4482f180b7, 0xbee0e08de39ce756, 0x3ec33b66d7d77264, 0xbea31eaafe73efd5, 0x3e80cbcc8d4c5c8a, 0xbe5a3c935dce3f7d,
     0x3e322666d739bec0, 0xbe05bb1bcf83ca73, 0x3dd51c38f8695ed3, 0xbd95c72be95e4d2c, 0xbd7fab216b9e0e49, 0x3d69ed18bae3ebbc],
    [0x401c000000000000, 0x3feffffc832750f2, 0x3ecbe6c3f33250ae, 0xbecbe6c0e8b4cc87, 0x3ec299d1e27c6e11, 0xbeb299c9c684a963,
     0x3e9dc2c27da3b603, 0xbe83d709ba5f714e, 0x3e66ac4e578b9b10, 0xbe46abb02c4368ed, 0x3e2425bb231a5e29, 0xbe001c6d95e3ae96,
     0x3dd76a553d7e7918, 0xbdaf2ac143fb6762, 0x3d8313ac38c6832b, 0xbd55a89c30203106, 0x3d2826b62056aa27, 0xbcf7534c4f3dfa71],
    [0x4024000000000000, 0x3feffffffdc96f35, 0x3e41b4865394f75f, 0xbe41b486526b0565, 0x3e379b5ddcca334c, 0xbe279b5dd4fb3d01,
     0x3e12e2afd9f7433e, 0xbdf92e3fc5ee63e0, 0x3ddcc74b8d3d5c42, 0xbdbcc749ca8079dd, 0x3d9992a4beac8662, 0xbd74755a00ea1fd3,
     0x3d4de0fa59416a39, 0xbd23eae52a3dbf57, 0x3cf7787935626685, 0xbccad6b3bb9eff65, 0x3ca313e31762f523, 0xbc730b73f1eaff20],
    [0x402c000000000000, 0x3fefffffffffcf58, 0x3d8853f01bda5f28, 0xbd8853f01bef63a4, 0x3d8037f57bc62c9a, 0xbd7037f57ae72aa6,
     0x3d59f320348679ba, 0xbd414cc030f2110e, 0x3d23c589137f92b4, 0xbd03c5883836b9d2, 0x3ce191ba5ed3fb67, 0xbcbc1c6c063bb7ac,
     0x3c948716cf3681b4, 0xbc6b5e3e9ca0955e, 0x3c401ffc49c6bc29, 0xbc12705ccd3dd884, 0x3bea37aa21895319, 0xbbba2cff8135d462],
    [0x4034000000000000, 0x3ff0000000000000, 0x3c73953c0197ef58, 0xbc73955be519be31, 0x3c6a2d4b50a2cff7, 0xbc5a2ca2bba78e86,
     0x3c44b61d9bbcc940, 0xbc2ba022e8d82a87, 0x3c107f8e2c8707a1, 0xbbf07a5416264aec, 0x3bc892450bad44c4, 0xbba3be9a4460fe00,
     0x3b873f9f2d2fda99, 0xbb5eca68e2c1ba2e, 0xbabf0b21acfa52ab, 0xba8e0a4c47ae75f5, 0x3ae5c7f1fd871496, 0xbab5a71b5f7d9035],
    [0x0000000000000000, 0x3ff0000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000,
     0x0000000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000,
     0x0000000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000, 0x0000000000000000],
], dtype=np.uint64).view(np.float64)

TANH_NUMPY_SIMD, TANH_LIBM = 0, 1


@numba.njit(inline="always", **_JIT)
def _tanh_numpy_simd(x):
    """float64 tanh exactly as numpy's SIMD kernel computes it (see the comment above)."""
    if x != x:
        return x
    a = abs(x)
    bits = _float_bits(a)
    if bits > 0x7fe7ffffffffffff:   # |x| beyond the kernel's huge threshold, or inf
        return math.copysign(1.0, x)
    idx = (bits >> 51) - 0x7f8      # exponent and first mantissa bit pick the subinterval
    if idx < 0:
        idx = 0
    elif idx >= 15:                 # |x| >= 24: the last row is the constant 1 (exactly 1.0)
        return math.copysign(1.0, x)
    c = _TANH_LUT[idx]
    y = a - c[0]
    r = _fma(c[17], y, c[16])
    r = _fma(r, y, c[15])
    r = _fma(r, y, c[14])
    r = _fma(r, y, c[13])
    r = _fma(r, y, c[12])
    r = _fma(r, y, c[11])
    r = _fma(r, y, c[10])
    r = _fma(r, y, c[9])
    r = _fma(r, y, c[8])
    r = _fma(r, y, c[7])
    r = _fma(r, y, c[6])
    r = _fma(r, y, c[5])
    r = _fma(r, y, c[4])
    r = _fma(r, y, c[3])
    r = _fma(r, y, c[2])
    r = _fma(r, y, c[1])
    return math.copysign(r, x)


@numba.njit(inline="always", **_JIT)
def _tanh(x, mode):
    """np.tanh of a float as numpy computes it here (``mode``: TANH_NUMPY_SIMD or TANH_LIBM)."""
    if mode == TANH_NUMPY_SIMD:
        return _tanh_numpy_simd(x)
    return math.tanh(x)


@numba.njit(**_JIT)
def _probe_kernels(x, y, mode_out):
    """Scalar math of the kernels on probe arrays, for :func:`math_probe` (rows in its order)."""
    n = x.shape[0]
    out = np.empty((10, n))
    for i in range(n):
        ax = abs(x[i])
        out[0, i] = math.sin(x[i])
        out[1, i] = math.cos(x[i])
        out[2, i] = math.atan(x[i])
        out[3, i] = math.atan2(x[i], y[i])
        out[4, i] = math.exp(x[i])
        out[5, i] = math.sqrt(ax)
        out[6, i] = _power(ax, 0.305)
        out[7, i] = _power(ax, 0.715)
        out[8, i] = _tanh_numpy_simd(x[i])
        out[9, i] = math.tanh(x[i])
    mode_out[0] = 0
    return out


_PROBE = None


def math_probe() -> dict:
    """How the kernels' scalar math compares with numpy's array math on this machine.

    Returns ``{"tanh": "numpy-simd" | "libm", "bitwise": bool, "mismatches": {name: count}}``;
    ``bitwise`` is True when every function the plant and the controller use (sin, cos, atan,
    atan2, exp, sqrt, pow, tanh) gives numpy's bits on 20,000 probe arguments, so the compiled
    loop reproduces the numpy reference bit for bit (on CPUs where numpy takes float64 sin, cos,
    ... from SVML, AVX-512, it agrees to rounding only). Computed once per process.
    """
    global _PROBE
    if _PROBE is None:
        rng = np.random.default_rng(20200126)
        x = np.concatenate([rng.normal(size=5000) * s for s in (1e-4, 0.05, 1.0, 10.0)])
        y = np.concatenate([rng.normal(size=5000) * s for s in (1.0, 0.1, 10.0, 1.0)])
        got = _probe_kernels(x, y, np.zeros(1, np.int64))
        ax = np.abs(x)
        want = (np.sin(x), np.cos(x), np.arctan(x), np.arctan2(x, y), np.exp(x), np.sqrt(ax),
                ax ** 0.305, ax ** 0.715)
        names = ("sin", "cos", "atan", "atan2", "exp", "sqrt", "pow 0.305", "pow 0.715")
        mism = {nm: int(np.sum(got[r] != w)) for r, (nm, w) in enumerate(zip(names, want))}
        np_tanh = np.tanh(x)
        simd_bad = int(np.sum(got[8] != np_tanh))
        libm_bad = int(np.sum(got[9] != np_tanh))
        tanh = "numpy-simd" if simd_bad <= libm_bad else "libm"
        mism["tanh"] = min(simd_bad, libm_bad)
        _PROBE = {"tanh": tanh, "bitwise": not any(mism.values()), "mismatches": mism}
    return _PROBE


# ---------------------------------------------------------------------------------------------
# numpy semantics of the elementwise helpers (nan propagates as in np.maximum / np.clip).

@numba.njit(inline="always", **_JIT)
def _maximum(a, b):
    """np.maximum for scalars: numpy's ``(a >= b || isnan(a)) ? a : b`` (nan propagates)."""
    return a if (a >= b or a != a) else b


@numba.njit(inline="always", **_JIT)
def _minimum(a, b):
    """np.minimum for scalars: numpy's ``(a <= b || isnan(a)) ? a : b`` (nan propagates)."""
    return a if (a <= b or a != a) else b


@numba.njit(inline="always", **_JIT)
def _clip(a, lo, hi):
    """np.clip for scalars: minimum(maximum(a, lo), hi)."""
    return _minimum(_maximum(a, lo), hi)


@numba.njit(inline="always", **_JIT)
def _sign(x):
    """np.sign for a float (0 at 0, nan for nan)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x  # +-0 or nan


@numba.njit(inline="always", **_JIT)
def _power(x, p):
    """``ndarray ** python_float`` as numpy evaluates it: square, sqrt and reciprocal for the
    exponents 2, 0.5 and -1 (numpy's fast paths), the C library's pow otherwise."""
    if p != 2.0 and p != 0.5 and p != -1.0:
        return x ** p
    if p == 2.0:
        return x * x
    if p == 0.5:
        return math.sqrt(x)
    return 1.0 / x


@numba.njit(inline="always", **_JIT)
def _interp(x, xp, fp):
    """np.interp for a scalar ``x`` (the same formula, left/right clamping, nan handling)."""
    n = xp.shape[0]
    if x != x:
        return x
    if x < xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:  # xp[lo] <= x < xp[hi]
        mid = (lo + hi) >> 1
        if x >= xp[mid]:
            lo = mid
        else:
            hi = mid
    if x == xp[lo]:
        return fp[lo]
    slope = (fp[lo + 1] - fp[lo]) / (xp[lo + 1] - xp[lo])
    res = slope * (x - xp[lo]) + fp[lo]
    if res != res:
        res = slope * (x - xp[lo + 1]) + fp[lo + 1]
        if res != res and fp[lo] == fp[lo + 1]:
            res = fp[lo]
    return res


# ---------------------------------------------------------------------------------------------
# Tire (ivdc_bench.tire).
#
# The four tires of a run are evaluated stage by stage (all four slip angles, then all four
# cornering stiffnesses, then the eight Magic Formula arguments, ...) instead of tire by tire:
# the same operations on the same operands, so the same bits, but consecutive library calls
# are independent and the CPU overlaps them. The step is a serial chain of some fifty
# transcendental calls, so this halves its latency.

# Rows of the wheel scratch array (N_WS, 4).
(W_COS, W_SIN, W_VLONG, W_VDEN, W_VLAT, W_KAPPA, W_ALPHA, W_FZ, W_FX, W_FY, W_SMOOTH, N_WS) = range(12)
# Rows of the tire scratch array (N_TS, 8): columns 0-3 the four tires' longitudinal
# (x) quantities, 4-7 their lateral (y) ones where a row has both.
(T_D, T_KX, T_KY, T_S, T_SX, T_SY, T_BX, T_ATAN, T_ARG, T_PEAK, N_TS) = range(11)


@numba.njit(inline="always", **_JIT)
def magic_formula_inner(bx, e, atan_bx):
    """Compiled twin of the argument of ivdc_bench.tire.magic_formula: ``Bx - E (Bx - atan Bx)``.

    Pacejka eq. 4.49; ``bx`` = B*x and its arctangent come from the previous stage.
    """
    return bx - e * (bx - atan_bx)


@numba.njit(_nrt=False, **_JIT)
def tire_forces(ws, mu_road, vp, ts):
    """Compiled twin of ivdc_bench.tire.tire_forces for the 4 tires of a run: Fx, Fy [N].

    Magic Formula ``D sin(C atan(Bx - E(Bx - atan Bx)))`` (Pacejka eq. 4.49) with
    load-dependent cornering stiffness (eq. 4.E25) and peak friction (eq. 4.E13 form), combined
    slip by normalised slips; ``Fy = -C_alpha alpha`` for small slip (thesis eq. 3.3). Reads
    the rows W_KAPPA (slip ratio), W_ALPHA (slip angle [rad]) and W_FZ (load [N]) of the wheel
    array ``ws`` and writes its rows W_FX, W_FY; ``vp`` is the run's parameter row, ``ts``
    (N_TS, 8) scratch.
    """
    fz0 = vp[V_FZ0]
    for w in range(4):
        fz = _maximum(ws[W_FZ, w], 0.0)
        # peak_friction: mu_road * scale * max(1 + load_sensitivity * (Fz - Fz0) / Fz0, 0.05)
        dfz = (_maximum(fz, 0.0) - fz0) / fz0
        mu = mu_road * vp[V_FSCALE] * _maximum(1.0 + vp[V_LSENS] * dfz, 0.05)
        ts[T_D, w] = mu * fz
        ts[T_KX, w] = _maximum(vp[V_PKX1] * fz, 1e-6)
        ts[T_ARG, w] = _maximum(fz, 0.0) / vp[V_KY_DEN]
    # cornering_stiffness: p_Ky1 Fz0 sin(2 atan(u)) = p_Ky1 Fz0 * 2u / (1 + u^2), u = Fz / (p_Ky2 Fz0)
    # (Pacejka eq. 4.E25; the same expression and order as ivdc_bench.tire.cornering_stiffness)
    for w in range(4):
        u = ts[T_ARG, w]
        ts[T_KY, w] = _maximum(vp[V_KY_AMP] * (2.0 * u / (1.0 + u * u)), 1e-6)
    c_x, c_y = vp[V_CX], vp[V_CY]
    for w in range(4):
        d_safe = _maximum(ts[T_D, w], 1e-6)
        b_x = ts[T_KX, w] / (c_x * d_safe)
        b_y = ts[T_KY, w] / (c_y * d_safe)
        kappa_m = vp[V_UPX] / b_x
        alpha_m = vp[V_UPY] / b_y
        sx = ws[W_KAPPA, w] / kappa_m
        sy = ws[W_ALPHA, w] / alpha_m
        s = math.sqrt(sx * sx + sy * sy)
        ts[T_S, w] = s
        ts[T_SX, w] = sx
        ts[T_SY, w] = sy
        ts[T_PEAK, w] = kappa_m
        ts[T_PEAK, 4 + w] = alpha_m
        s_safe = 1.0 if s < 1e-9 else s
        ts[T_BX, w] = b_x * (s_safe * kappa_m)          # B x of the pure-slip curve at s
        ts[T_BX, 4 + w] = b_y * (s_safe * alpha_m)
    for c in range(8):
        ts[T_ATAN, c] = math.atan(ts[T_BX, c])
    e_x, e_y = vp[V_EX], vp[V_EY]
    for w in range(4):
        ts[T_ARG, w] = math.atan(magic_formula_inner(ts[T_BX, w], e_x, ts[T_ATAN, w]))
        ts[T_ARG, 4 + w] = math.atan(magic_formula_inner(ts[T_BX, 4 + w], e_y, ts[T_ATAN, 4 + w]))
    for w in range(4):
        d = ts[T_D, w]
        s = ts[T_S, w]
        mf_x = d * math.sin(c_x * ts[T_ARG, w])
        mf_y = d * math.sin(c_y * ts[T_ARG, 4 + w])
        # Pure-slip curve at the combined slip, per unit normalised slip; linear limit for s -> 0.
        if s < 1e-9:
            fx_per_s = ts[T_KX, w] * ts[T_PEAK, w]
            fy_per_s = ts[T_KY, w] * ts[T_PEAK, 4 + w]
        else:
            fx_per_s = mf_x / s
            fy_per_s = mf_y / s
        ws[W_FX, w] = fx_per_s * ts[T_SX, w]
        ws[W_FY, w] = -fy_per_s * ts[T_SY, w]


# ---------------------------------------------------------------------------------------------
# Load transfer (ivdc_bench.load_transfer).

@numba.njit(inline="always", **_JIT)
def wheel_loads(ax_mps2, ay_mps2, phi_rad, phi_dot_rad_s, vp, ws):
    """Compiled twin of ivdc_bench.load_transfer.wheel_loads: Fz of LF, RF, LR, RR [N] into row W_FZ of ``ws``.

    Longitudinal transfer ``m h a_x / L``; lateral transfer per axle split by the roll-stiffness
    distribution, geometric part at the roll-axis height, unsprung part at wheel-centre height
    (Gillespie ch. 8; thesis Table 3.1 geometry). Lifted wheels are clipped at zero.
    """
    fz_f, fz_r = vp[V_FZF], vp[V_FZR]
    d_long = vp[V_MH] * ax_mps2 / vp[V_TWO_WB]  # per wheel, to the front
    m_roll = vp[V_KROLL] * phi_rad + vp[V_CROLL] * phi_dot_rad_s
    geo_f = vp[V_GEO_F] * ay_mps2
    geo_r = vp[V_GEO_R] * ay_mps2
    uns = vp[V_UNS] * ay_mps2
    d_lat_f = (vp[V_KF] * m_roll + geo_f + uns) / vp[V_TRACK]   # moved from left to right wheel
    d_lat_r = (vp[V_ONE_M_KF] * m_roll + geo_r + uns) / vp[V_TRACK]
    ws[W_FZ, 0] = _maximum(fz_f - d_long - d_lat_f, 0.0)
    ws[W_FZ, 1] = _maximum(fz_f - d_long + d_lat_f, 0.0)
    ws[W_FZ, 2] = _maximum(fz_r + d_long - d_lat_r, 0.0)
    ws[W_FZ, 3] = _maximum(fz_r + d_long + d_lat_r, 0.0)


# ---------------------------------------------------------------------------------------------
# The 8-DOF plant (ivdc_bench.vehicle).

@numba.njit(_nrt=False, **_JIT)
def rhs(x, road_wheel_angle, brake, drive, mu, ax_prev, ay_prev, vp, tanh_mode, ws, ts, dx, jac, der):
    """Compiled twin of ivdc_bench.vehicle.rhs for one run: 8-DOF right-hand side (eqs. 3.4-3.8).

    ``x`` (12,) state; writes ``dx`` (12,), ``jac`` (4,) the wheel-spin self-coupling bound of
    the linearly implicit step, ``der`` (16,) derived outputs (a_x, a_y, beta, beta_dot, slip
    angles x4, Fz x4, wheel-frame Fy x4); ``ws`` (N_WS, 4) and ``ts`` (N_TS, 8) are scratch.
    Wheels in the order LF, RF, LR, RR; sums over the wheels in that order, as numpy's.
    """
    vx, vy, r = x[veh.VX], x[veh.VY], x[veh.R]
    phi, phid = x[veh.PHI], x[veh.PHI_DOT]
    psi = x[veh.PSI]
    radius = vp[V_RADIUS]
    # Body-only library calls first (independent of the tires: they overlap with them).
    sin_phi = math.sin(phi)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    side_slip = math.atan2(vy, vx)

    # Steer angle: the AFS correction is already in the front road-wheel angle, both front
    # wheels alike (thesis section 4.6; no Ackermann); rear wheels unsteered.
    cos_f, sin_f = math.cos(road_wheel_angle), math.sin(road_wheel_angle)
    wheel_loads(ax_prev, ay_prev, phi, phid, vp, ws)
    for w in range(4):
        cos_d = cos_f if w < 2 else 1.0
        sin_d = sin_f if w < 2 else 0.0
        ws[W_COS, w] = cos_d
        ws[W_SIN, w] = sin_d
        # Contact-point velocities in body axes, then in wheel axes.
        v_bx = vx - r * vp[V_Y0 + w]
        v_by = vy + r * vp[V_X0 + w]
        v_long = v_bx * cos_d + v_by * sin_d
        v_den = _maximum(abs(v_long), veh.V_SLIP_FLOOR_MPS)
        ws[W_VLONG, w] = v_long
        ws[W_VDEN, w] = v_den
        ws[W_VLAT, w] = -v_bx * sin_d + v_by * cos_d
        ws[W_KAPPA, w] = (x[veh.W_FL + w] * radius - v_long) / v_den     # slip ratio
    for w in range(4):
        ws[W_ALPHA, w] = math.atan2(ws[W_VLAT, w], ws[W_VDEN, w])  # slip angle (eqs. 3.1-3.2)
    for w in range(4):
        ws[W_SMOOTH, w] = _tanh(x[veh.W_FL + w] / veh.OMEGA_SMOOTH_RAD_S, tanh_mode)
    tire_forces(ws, mu, vp, ts)

    sum_fx = 0.0
    sum_fy = 0.0
    sum_mz = 0.0
    for w in range(4):
        fx_w, fy_w, fz_w = ws[W_FX, w], ws[W_FY, w], ws[W_FZ, w]
        cos_d, sin_d = ws[W_COS, w], ws[W_SIN, w]
        # Tire forces in body axes and their resultants.
        fx_b = fx_w * cos_d - fy_w * sin_d
        fy_b = fx_w * sin_d + fy_w * cos_d
        sum_fx += fx_b
        sum_fy += fy_b
        sum_mz += vp[V_X0 + w] * fy_b - vp[V_Y0 + w] * fx_b
        # Eq. 3.8: wheel spin. Rolling resistance and brake torque oppose the spin and fade out
        # smoothly through zero wheel speed.
        smooth = ws[W_SMOOTH, w]
        t_resist = (brake[w] + vp[V_FR] * fz_w * radius) * smooth
        dx[veh.W_FL + w] = (drive[w] - radius * fx_w - t_resist) / vp[V_IW]
        # Upper bound of the wheel's self-coupling: tire slip stiffness plus smoothed torques.
        d_smooth = (1.0 - smooth * smooth) / veh.OMEGA_SMOOTH_RAD_S
        jac[w] = -(radius * radius * (vp[V_PKX1] * _maximum(fz_w, 0.0)) / ws[W_VDEN, w]
                   + (brake[w] + vp[V_FR] * fz_w * radius) * d_smooth) / vp[V_IW]
        der[D_ALPHA + w] = ws[W_ALPHA, w]
        der[D_FZ + w] = fz_w
        der[D_FY + w] = fy_w

    m = vp[V_M]
    # Eqs. 3.4, 3.5, 3.7 solved together for (v_y_dot, r_dot, phi_ddot).
    b_lat = sum_fy - m * vx * r
    b_yaw = sum_mz
    b_roll = (vp[V_MSHS] * vx * r + vp[V_MSGHS] * sin_phi
              - vp[V_KROLL] * phi - vp[V_CROLL] * phid)
    vy_dot = vp[V_MI00] * b_lat + vp[V_MI01] * b_yaw + vp[V_MI02] * b_roll
    r_dot = vp[V_MI10] * b_lat + vp[V_MI11] * b_yaw + vp[V_MI12] * b_roll
    phi_ddot = vp[V_MI20] * b_lat + vp[V_MI21] * b_yaw + vp[V_MI22] * b_roll
    # Eq. 3.6: longitudinal motion.
    vx_dot = sum_fx / m + vy * r - vp[V_MSHS_M] * r * phid

    dx[veh.VX] = vx_dot
    dx[veh.VY] = vy_dot
    dx[veh.R] = r_dot
    dx[veh.PHI] = phid
    dx[veh.PHI_DOT] = phi_ddot
    dx[veh.X] = vx * cpsi - vy * spsi
    dx[veh.Y] = vx * spsi + vy * cpsi
    dx[veh.PSI] = r

    speed2 = _maximum(vx * vx + vy * vy, 1e-6)
    der[D_AX] = vx_dot - vy * r
    der[D_AY] = vy_dot + vx * r
    der[D_BETA] = side_slip
    der[D_BETA_RATE] = (vx * vy_dot - vy * vx_dot) / speed2


@numba.njit(inline="always", **_JIT)
def drive_torque(x, target_speed, vp, drive):
    """Compiled twin of ivdc_bench.simulation._drive_torque: per-wheel drive torque into ``drive``.

    Speed hold (P on speed) limited by the wheel-torque and engine-power limits, or coast (nan
    target). Returns the total [N*m].
    """
    omega_sum = ((x[veh.W_FL] + x[veh.W_FR]) + x[veh.W_RL]) + x[veh.W_RR]
    omega_mean = _maximum(omega_sum / 4.0, 1.0)
    demand = vp[V_GAIN] * (target_speed - x[veh.VX]) * vp[V_RADIUS]
    limit = _minimum(vp[V_MAX_TORQUE], vp[V_MAX_POWER] / omega_mean)
    total = 0.0 if target_speed != target_speed else _clip(demand, 0.0, limit)
    drive[0] = vp[V_FF_HALF] * total
    drive[1] = vp[V_FF_HALF] * total
    drive[2] = vp[V_RF_HALF] * total
    drive[3] = vp[V_RF_HALF] * total
    return total


# ---------------------------------------------------------------------------------------------
# The IVDC (ivdc_bench.controller).

@numba.njit(inline="always", **_JIT)
def sign_substitute(s, kind, half_b, tanh_mode):
    """Compiled twin of ivdc_bench.controller.sliding_mode.sign_substitute (eq. 4.35).

    kind 0 = "exp" ``tanh(b s / 2)``, 1 = "sat", 2 = "sgn"; ``half_b`` = 0.5 * b.
    """
    if kind == 0:
        return _tanh(half_b * s, tanh_mode)
    if kind == 1:
        return _clip(s, -1.0, 1.0)
    return _sign(s)


@numba.njit(inline="always", **_JIT)
def sig(x, power):
    """Compiled twin of ivdc_bench.controller.sliding_mode.sig: ``|x|^power sgn(x)`` (eq. 4.22 footnote).

    The sign as a branch-free ``(x > 0) - (x < 0)``: it differs from np.sign only for nan x,
    where ``|x|^power`` is nan already.
    """
    return _power(abs(x), power) * (np.float64(x > 0.0) - np.float64(x < 0.0))


@numba.njit(inline="always", **_JIT)
def nftsm_surface(e, sig_e_gamma1, sig_e_dot_gamma2, alpha, beta):
    """Compiled twin of ivdc_bench.controller.sliding_mode.nftsm_surface (eqs. 4.22, 4.28).

    ``s = e + alpha sig(e, gamma1) + beta sig(e_dot, gamma2)``, the two odd powers given.
    """
    return e + alpha * sig_e_gamma1 + beta * sig_e_dot_gamma2


@numba.njit(inline="always", **_JIT)
def nftsm_control(pow_e, pow_e_dot, s, alpha_gamma1, beta_gamma2, k1, k2, f_e_dot, f_s):
    """Compiled twin of ivdc_bench.controller.sliding_mode.nftsm_control (eqs. 4.23, 4.29, errata applied).

    ``(1 + alpha gamma1 |e|^(gamma1-1)) / (beta gamma2) |e_dot|^(2-gamma2) f(e_dot) + k1 f(s) + k2 s``
    with the powers ``|e|^(gamma1-1)``, ``|e_dot|^(2-gamma2)`` and the products
    ``alpha*gamma1``, ``beta*gamma2`` given.
    """
    return ((1.0 + alpha_gamma1 * pow_e) / beta_gamma2 * pow_e_dot * f_e_dot + k1 * f_s + k2 * s)


@numba.njit(_nrt=False, **_JIT)
def controller_step(cs, hw, yaw_rate, ay, vx_meas, dt_s, cp, flags, rho_chi, rho_values, out,
                    act_afs, act_dyc, record_due):
    """Compiled twin of ivdc_bench.controller.ivdc.controller_step for one run (eqs. 4.1-4.36).

    ``cs`` (5,) ECU memory (side-slip estimate, yaw-angle error, ITSM integral, previous desired
    side slip, previous applied correction) is advanced in place; the commands and internal
    signals go to ``out`` (ControllerOutput order, brake command 4 columns).

    Only what is observable is evaluated: the AFS law when the AFS acts (``act_afs``) or an
    output is recorded before the next ECU period (``record_due``); the DYC law when the DYC
    acts and is above its threshold (below it the brake command is zero, eq. 4.30-4.33 are not
    needed) or an output is recorded. The outputs not evaluated keep their last values: they
    act on nothing (a command times a zero actuation flag) and are not recorded.
    """
    kind = flags[F_SIGN_KIND]
    tanh_mode = flags[F_TANH]
    half_b = cp[C_HALF_B]
    vx = _maximum(vx_meas, ref.V_MIN_MPS)
    r = yaw_rate

    delta_est = hw / cp[C_STEER_RATIO]                          # Fig. 3.4
    beta_dot = ay / _maximum(vx, ref.V_MIN_MPS) - r              # eq. 4.1
    beta = cs[0] + beta_dot * dt_s                               # eq. 4.2 (forward Euler)

    # Eqs. 4.3, 4.4 (k_u precomputed), 4.6: desired yaw rate, bounded by 0.85 mu g / v_x.
    vx2 = vx * vx
    r_des = _clip(vx / (cp[C_WB] + cp[C_KU] * vx2) * delta_est,
                  -(cp[C_YAW_BOUND_C] / _maximum(vx, ref.V_MIN_MPS)),
                  cp[C_YAW_BOUND_C] / _maximum(vx, ref.V_MIN_MPS))
    if flags[F_ZERO_TARGET] != 0:
        beta_des = 0.0                                           # section 5.2, case 2
    else:                                                        # eqs. 4.5, 4.7
        beta_des = _clip((cp[C_LR] - cp[C_LFM] * vx2 / cp[C_SS_DEN]) / (cp[C_WB] + cp[C_KU] * vx2) * delta_est,
                         -cp[C_SS_BOUND], cp[C_SS_BOUND])
    beta_des_dot = (beta_des - cs[3]) / dt_s

    # Eq. 4.8: stability index, clipped to [0, 1]; rho(chi) of Fig. 4.5 or the override.
    chi = _minimum(abs((beta_dot / DEG) / 24.0 + 4.0 * (beta / DEG) / 24.0), 1.0)
    rho = cp[C_RHO_OVERRIDE]
    if rho != rho:
        rho = _interp(chi, rho_chi, rho_values)

    beta_err = beta - beta_des
    beta_err_dot = beta_dot - beta_des_dot
    yaw_err = r - r_des                                          # psi_err_dot (4.21)
    yaw_angle_err = cs[1] + yaw_err * dt_s
    wheel_angle = delta_est + cs[4]                              # mean front road-wheel angle

    afs_due = act_afs or record_due
    # ITSM integral (eq. 4.16, beta_err(0) = 0): the last piece of the ECU's memory. When the
    # AFS law will be needed, its powers are evaluated beside this one (they overlap).
    sig_ss = sig(beta_err, cp[C_SS_G])
    if afs_due:
        sig_yaw_e = sig(yaw_angle_err, cp[C_YAW_G1])             # eq. 4.22
        sig_yaw_ed = sig(yaw_err, cp[C_YAW_G2])
        pow_yaw_e = _power(abs(yaw_angle_err), cp[C_YAW_G1M1])   # eq. 4.23
        pow_yaw_ed = _power(abs(yaw_err), cp[C_YAW_2MG2])
        f_yaw_err = sign_substitute(yaw_err, kind, half_b, tanh_mode)      # eq. 4.35
    else:
        sig_yaw_e = sig_yaw_ed = pow_yaw_e = pow_yaw_ed = f_yaw_err = 0.0
    integrand = cp[C_SS_HALF_A] * beta_err + cp[C_SS_C] * sig_ss
    itsm_int = cs[2] + integrand * dt_s
    cs[0] = beta
    cs[1] = yaw_angle_err
    cs[2] = itsm_int
    cs[3] = beta_des
    if not (act_afs or act_dyc or record_due):
        return
    s_b1 = beta_err - 0.0 + itsm_int                             # ITSM surface (eq. 4.16)
    oversteer = abs(r) - abs(r_des)                              # Appendix C u1
    dyc_active = abs(oversteer) > cp[C_DYC_THRESHOLD]            # section 4.4.2
    out[O_R_DES] = r_des
    out[O_BETA_DES] = beta_des
    out[O_BETA_EST] = beta
    out[O_BETA_RATE_EST] = beta_dot
    out[O_CHI] = chi
    out[O_RHO] = rho
    out[O_S_B1] = s_b1
    out[O_DYC_ACTIVE] = 1.0 if dyc_active else 0.0

    if afs_due:
        f_sb1 = sign_substitute(s_b1, kind, half_b, tanh_mode)
        s_psi = nftsm_surface(yaw_angle_err, sig_yaw_e, sig_yaw_ed, cp[C_YAW_A], cp[C_YAW_B])
        f_spsi = sign_substitute(s_psi, kind, half_b, tanh_mode)

        # AFS, side slip: ITSM lateral force (eq. 4.17) and its road-wheel angle (eq. 4.18).
        fy_star = cp[C_NEG_M] * vx * (integrand - r + cp[C_SS_HALF_A] * s_b1
                                      + cp[C_SS_B_SQRT2] * f_sb1 + cp[C_SS_K] * f_sb1)
        delta_b = (fy_star + cp[C_RWF_1] * beta - cp[C_RWF_2] * r / vx) / cp[C_RWF_3]

        # AFS, yaw: NFTSM (eqs. 4.23-4.24) with M_AFS* = rho M_AFS (eq. 4.34, Fig. B.5).
        m_afs = -cp[C_IZZ] * nftsm_control(pow_yaw_e, pow_yaw_ed, s_psi, cp[C_YAW_AG1], cp[C_YAW_BG2],
                                            cp[C_YAW_K1], cp[C_YAW_K2], f_yaw_err, f_spsi)
        m_afs_star = rho * m_afs
        delta_psi = (m_afs_star - cp[C_RWF_2] * beta + cp[C_RWM_4] * r / vx) / cp[C_RWM_5]  # eq. 4.24

        # Blend (eq. 4.36 fixed, or eq. 5.2 variable) and the correction of section 4.6.
        if flags[F_VARIABLE] != 0:
            delta_w = (1.0 - chi) * delta_psi + chi * delta_b
        else:
            delta_w = cp[C_W1] * delta_psi + cp[C_W2] * delta_b
        correction = delta_w - delta_est
        cs[4] = correction
        out[O_AFS] = correction
        out[O_S_YAW] = s_psi
        out[O_M_AFS] = m_afs_star
        out[O_DELTA_YAW] = delta_psi
        out[O_DELTA_B] = delta_b

    if record_due or (act_dyc and dyc_active):
        # DYC: NFTSM side slip (eqs. 4.28-4.29), M_DYC* = (1 - rho) M_DYC (eq. 4.34).
        sig_dyc_e = sig(beta_err, cp[C_DYC_G1])                  # eq. 4.28
        sig_dyc_ed = sig(beta_err_dot, cp[C_DYC_G2])
        pow_dyc_e = _power(abs(beta_err), cp[C_DYC_G1M1])        # eq. 4.29
        pow_dyc_ed = _power(abs(beta_err_dot), cp[C_DYC_2MG2])
        f_beta_err_dot = sign_substitute(beta_err_dot, kind, half_b, tanh_mode)
        s_b2 = nftsm_surface(beta_err, sig_dyc_e, sig_dyc_ed, cp[C_DYC_A], cp[C_DYC_B])
        f_sb2 = sign_substitute(s_b2, kind, half_b, tanh_mode)
        m_dyc = cp[C_IZZ] * nftsm_control(pow_dyc_e, pow_dyc_ed, s_b2, cp[C_DYC_AG1], cp[C_DYC_BG2],
                                           cp[C_DYC_K1], cp[C_DYC_K2], f_beta_err_dot, f_sb2)
        m_dyc_star = (1.0 - rho) * m_dyc
        out[O_S_B2] = s_b2
        out[O_M_DYC] = m_dyc_star
        if dyc_active:
            # Brake allocation (eqs. 4.30-4.33, Appendix C dfbrk): lever arm of a braking force
            # on a steered front wheel (eqs. 4.32-4.33).
            max_t = cp[C_MAX_BRAKE]
            lever_front = cp[C_HALF_TRACK] * math.cos(wheel_angle) - cp[C_LF] * math.sin(wheel_angle)
            t_over = abs(cp[C_RADIUS] / lever_front * m_dyc_star)    # eqs. 4.32-4.33
            t_under = abs(cp[C_UNDER] * m_dyc_star)                  # eqs. 4.30-4.31
            over = oversteer > 0.0
            under = oversteer < 0.0
            left = wheel_angle > 0.0
            right = wheel_angle < 0.0
            out[O_BRAKE + 0] = _minimum(t_over if (over and right) else 0.0, max_t)    # LF (4.33)
            out[O_BRAKE + 1] = _minimum(t_over if (over and left) else 0.0, max_t)     # RF (4.32)
            out[O_BRAKE + 2] = _minimum(t_under if (under and left) else 0.0, max_t)   # LR (4.30)
            out[O_BRAKE + 3] = _minimum(t_under if (under and right) else 0.0, max_t)  # RR (4.31)
            return
    if not dyc_active:
        for w in range(4):
            out[O_BRAKE + w] = 0.0


# ---------------------------------------------------------------------------------------------
# The loop.

@numba.njit(**_JIT)
def advance(k0, k1, n_steps, every, ctrl_every, hw, vp_all, cp_all, sp, flags, rho_chi, rho_values,
            kst, ist, rec):
    """Compiled twin of the step loop of ivdc_bench.simulation.simulate, steps ``k0 .. k1-1``.

    ``hw[k - k0, i]`` is the handwheel angle of run ``i`` at step ``k``; ``kst`` / ``ist`` the
    float / integer state of every run (passed in and out between chunks); ``rec`` (signal,
    run, sample) the record. A run that stops is skipped from then on.
    """
    n = vp_all.shape[0]
    dt = sp[S_DT]
    ctrl_dt = sp[S_CTRL_DT]
    rate_step = sp[S_RATE_STEP]
    max_angle = sp[S_MAX_ANGLE]
    heading_on = flags[F_HEADING_ON] != 0
    tanh_mode = flags[F_TANH]
    x = np.empty(veh.N_STATES)
    x_new = np.empty(veh.N_STATES)
    dx = np.empty(veh.N_STATES)
    jac = np.empty(4)
    der = np.empty(N_DER)
    ws = np.empty((N_WS, 4))
    ts = np.empty((N_TS, 8))
    drive = np.empty(4)
    brake = np.empty(4)
    cs = np.empty(5)
    out = np.empty(N_OUT)
    for i in range(n):
        if ist[i, I_ALIVE] == 0:
            continue
        vp = vp_all[i]
        cp = cp_all[i]
        for c in range(veh.N_STATES):
            x[c] = kst[i, c]
        for c in range(5):
            cs[c] = kst[i, K_BETA_EST + c]
        for c in range(4):
            brake[c] = kst[i, K_BRAKE + c]
        for c in range(N_OUT):
            out[c] = kst[i, K_OUT + c]
        correction = kst[i, K_CORR]
        ax = kst[i, K_AX]
        ay = kst[i, K_AY]
        event_t = kst[i, K_EVENT_T]
        heading0 = kst[i, K_HEADING0]
        outcome = ist[i, I_OUTCOME]
        alive = True
        mu = vp[V_MU]
        target = vp[V_TARGET]
        act_afs = vp[V_ACT_AFS]
        act_dyc = vp[V_ACT_DYC]
        brake_alpha = vp[V_BRAKE_ALPHA]
        afs_acts = act_afs != 0.0
        dyc_acts = act_dyc != 0.0
        # Next ECU step and next recorded step (counters instead of a modulo per step).
        next_ctrl = (k0 + ctrl_every - 1) // ctrl_every * ctrl_every
        next_rec = (k0 + every - 1) // every * every
        for k in range(k0, k1):
            t = k * dt
            hwk = hw[k - k0, i]
            if k == next_ctrl:
                next_ctrl += ctrl_every
                # An ECU output is recorded before the next ECU period if the next recorded
                # step comes before the next ECU step.
                record_due = next_rec < next_ctrl and next_rec <= n_steps
                controller_step(cs, hwk, x[veh.R], ay, x[veh.VX], ctrl_dt, cp, flags, rho_chi, rho_values,
                                out, afs_acts, dyc_acts, record_due)
            # Actuators: AFS authority (rate, then angle), brake lag (exact discretisation).
            correction = _clip(correction + _clip(out[O_AFS] * act_afs - correction, -rate_step, rate_step),
                               -max_angle, max_angle)
            for w in range(4):
                brake[w] = brake[w] + (out[O_BRAKE + w] * act_dyc - brake[w]) * brake_alpha
            cs[4] = correction
            drive_total = drive_torque(x, target, vp, drive)
            delta = hwk / vp[V_STEER_RATIO] + correction
            rhs(x, delta, brake, drive, mu, ax, ay, vp, tanh_mode, ws, ts, dx, jac, der)

            if k == next_rec:
                next_rec += every
                j = k // every
                rec[0, i, j] = hwk
                rec[1, i, j] = delta
                rec[2, i, j] = correction
                rec[3, i, j] = out[O_AFS]
                rec[4, i, j] = x[veh.R]
                rec[5, i, j] = out[O_R_DES]
                rec[6, i, j] = der[D_AY]
                rec[7, i, j] = der[D_AX]
                rec[8, i, j] = x[veh.VX]
                rec[9, i, j] = x[veh.VY]
                rec[10, i, j] = der[D_BETA]
                rec[11, i, j] = der[D_BETA_RATE]
                rec[12, i, j] = out[O_BETA_DES]
                rec[13, i, j] = out[O_BETA_EST]
                rec[14, i, j] = out[O_BETA_RATE_EST]
                rec[15, i, j] = out[O_CHI]
                rec[16, i, j] = out[O_RHO]
                rec[17, i, j] = out[O_S_YAW]
                rec[18, i, j] = out[O_S_B1]
                rec[19, i, j] = out[O_S_B2]
                rec[20, i, j] = out[O_M_AFS]
                rec[21, i, j] = out[O_M_DYC]
                rec[22, i, j] = out[O_DELTA_YAW]
                rec[23, i, j] = out[O_DELTA_B]
                rec[24, i, j] = out[O_DYC_ACTIVE]
                for w in range(4):
                    rec[25 + w, i, j] = brake[w]
                rec[29, i, j] = drive_total
                rec[30, i, j] = x[veh.X]
                rec[31, i, j] = x[veh.Y]
                rec[32, i, j] = x[veh.PSI]
                rec[33, i, j] = x[veh.PHI]
                for w in range(4):
                    rec[34 + w, i, j] = der[D_FZ + w]
                    rec[38 + w, i, j] = der[D_ALPHA + w]
                    rec[42 + w, i, j] = der[D_FY + w]
            if k == n_steps:
                break

            # Linearly implicit Euler: explicit body, implicit diagonal for the wheel spins.
            finite = True
            for c in range(veh.N_STATES):
                if veh.W_FL <= c <= veh.W_RR:
                    v = x[c] + dt * dx[c] / (1.0 - dt * jac[c - veh.W_FL])
                else:
                    v = x[c] + dt * dx[c]
                x_new[c] = v
                if not math.isfinite(v):
                    finite = False
            ax, ay = der[D_AX], der[D_AY]

            if not finite:
                outcome = 2
                if event_t != event_t:
                    event_t = t
            beta = abs(der[D_BETA])
            spun = beta > sp[S_SPIN]
            if heading_on:
                spun = spun or abs(x[veh.PSI] - heading0) > sp[S_HEADING]
            if finite and spun and outcome == 0:
                outcome = 1
                event_t = t
            if (not finite) or beta > sp[S_ABORT]:
                ist[i, I_N_VALID] = k // every + 1
                alive = False
                break
            for c in range(veh.N_STATES):
                x[c] = x_new[c]

        for c in range(veh.N_STATES):
            kst[i, c] = x[c]
        for c in range(5):
            kst[i, K_BETA_EST + c] = cs[c]
        for c in range(4):
            kst[i, K_BRAKE + c] = brake[c]
        for c in range(N_OUT):
            kst[i, K_OUT + c] = out[c]
        kst[i, K_CORR] = correction
        kst[i, K_AX] = ax
        kst[i, K_AY] = ay
        kst[i, K_EVENT_T] = event_t
        ist[i, I_OUTCOME] = outcome
        ist[i, I_ALIVE] = 1 if alive else 0


# ---------------------------------------------------------------------------------------------
# Python side: parameters, handwheel table, chunks, Response.

def _per_run(value, n, name="parameter"):
    """A scalar or per-run parameter: a float, or an (n,) float64 array."""
    if isinstance(value, (float, int)):
        return float(value)
    a = np.asarray(value, dtype=float)
    if a.size == 1:
        return float(a.reshape(()))
    if a.size == n:
        return a.reshape(n)
    raise ValueError(f"{name}: expected a scalar or {n} per-run values, got shape {a.shape}")


_ROW_CACHE: dict = {}
_ROW_CACHE_SIZE = 64


def _hashable(key) -> bool:
    """True for parameters of plain scalars (a per-run array makes a tuple unhashable)."""
    try:
        hash(key)
    except TypeError:
        return False
    return True


def _cached_rows(key, build):
    """``build()`` memoised on ``key`` when the key is hashable (parameters of plain scalars)."""
    if not _hashable(key):   # per-run arrays in the parameters: build every time
        return build()
    rows = _ROW_CACHE.get(key)
    if rows is None:
        if len(_ROW_CACHE) >= _ROW_CACHE_SIZE:
            _ROW_CACHE.clear()
        rows = _ROW_CACHE[key] = build()
        rows.setflags(write=False)
    return rows


def vehicle_rows(p: veh.VehicleParams, batch, dt: float) -> np.ndarray:
    """The (n, N_VP) parameter rows of the plant, driver and road, by the reference's expressions.

    Every constant is computed from the raw parameters (floats or arrays) by the same
    expression, in the same order, as the numpy reference computes it each step. The plant's
    part is memoised for parameters of plain floats.
    """
    n = len(batch.labels)
    rows = np.empty((n, N_VP))
    m = 1 if _hashable(p) else n
    rows[:] = _cached_rows(("plant", p, dt, m), lambda: _plant_rows(p, dt, m))
    rows[:, V_MU] = batch.mu
    rows[:, V_TARGET] = batch.target_speed_mps
    rows[:, V_ACT_AFS] = np.asarray(batch.actuate_afs).astype(float)
    rows[:, V_ACT_DYC] = np.asarray(batch.actuate_dyc).astype(float)
    return rows


def _plant_rows(p: veh.VehicleParams, dt: float, n: int) -> np.ndarray:
    """The plant and driver columns of :func:`vehicle_rows`, (n, N_VP)."""
    rows = np.full((n, N_VP), np.nan)

    def put(col, value, name):
        rows[:, col] = _per_run(value, n, name)

    geom = veh.geometry(p)
    minv = np.broadcast_to(geom.minv, (n, 3, 3))
    xi = np.broadcast_to(geom.xi, (n, 4))
    yi = np.broadcast_to(geom.yi, (n, 4))
    m, ms = p.mass_kg, p.sprung_mass_kg
    hs = p.cg_height_m - p.roll_axis_height_m
    put(V_M, m, "mass_kg")
    put(V_MSHS, ms * hs, "ms*hs")
    put(V_MSGHS, ms * G * hs, "ms*G*hs")
    put(V_MSHS_M, ms * hs / m, "ms*hs/m")
    put(V_KROLL, p.roll_stiffness_nm_per_rad, "roll_stiffness_nm_per_rad")
    put(V_CROLL, p.roll_damping_nms_per_rad, "roll_damping_nms_per_rad")
    for a in range(3):
        for b in range(3):
            rows[:, V_MI00 + 3 * a + b] = minv[:, a, b]
    rows[:, V_X0:V_X0 + 4] = xi
    rows[:, V_Y0:V_Y0 + 4] = yi
    put(V_RADIUS, p.wheel_radius_m, "wheel_radius_m")
    put(V_IW, p.wheel_inertia_kgm2, "wheel_inertia_kgm2")
    put(V_FR, p.rolling_resistance_coeff, "rolling_resistance_coeff")
    put(V_STEER_RATIO, p.steering_ratio, "steering_ratio")
    # Load transfer (ivdc_bench.load_transfer.wheel_loads).
    wheelbase = p.lf_m + p.lr_m
    fz_f, fz_r = static_axle_loads(p)
    put(V_FZF, fz_f, "static front load")
    put(V_FZR, fz_r, "static rear load")
    put(V_MH, p.mass_kg * p.cg_height_m, "m*h")
    put(V_TWO_WB, 2.0 * wheelbase, "2L")
    kf = p.roll_stiffness_front_fraction
    put(V_KF, kf, "roll_stiffness_front_fraction")
    put(V_ONE_M_KF, 1.0 - np.asarray(kf, float), "1 - kf")
    put(V_GEO_F, p.sprung_mass_kg * (p.lr_m / wheelbase) * p.roll_axis_height_m, "geometric front")
    put(V_GEO_R, p.sprung_mass_kg * (p.lf_m / wheelbase) * p.roll_axis_height_m, "geometric rear")
    put(V_UNS, 0.5 * (p.mass_kg - p.sprung_mass_kg) * p.wheel_radius_m, "unsprung")
    put(V_TRACK, p.track_m, "track_m")
    # Tire (ivdc_bench.tire).
    t = p.tire
    put(V_FZ0, t.nominal_load_n, "tire.nominal_load_n")
    put(V_KY_AMP, t.p_ky1 * t.nominal_load_n, "tire.p_ky1*Fz0")
    put(V_KY_DEN, t.p_ky2 * t.nominal_load_n, "tire.p_ky2*Fz0")
    put(V_CY, t.c_y, "tire.c_y")
    put(V_EY, t.e_y, "tire.e_y")
    put(V_PKX1, t.p_kx1, "tire.p_kx1")
    put(V_CX, t.c_x, "tire.c_x")
    put(V_EX, t.e_x, "tire.e_x")
    put(V_LSENS, t.load_sensitivity, "tire.load_sensitivity")
    put(V_FSCALE, t.peak_friction_scale, "tire.peak_friction_scale")
    put(V_UPY, t.u_peak_y, "tire.u_peak_y")
    put(V_UPX, t.u_peak_x, "tire.u_peak_x")
    # Driver, brakes, road, actuation.
    ff = p.front_torque_fraction
    put(V_GAIN, p.speed_gain_n_per_mps, "speed_gain_n_per_mps")
    put(V_MAX_TORQUE, p.max_wheel_torque_nm, "max_wheel_torque_nm")
    put(V_MAX_POWER, p.max_power_w, "max_power_w")
    put(V_FF_HALF, 0.5 * ff, "0.5*front_torque_fraction")
    put(V_RF_HALF, 0.5 * (1 - np.asarray(ff, float)), "0.5*(1 - ff)")
    put(V_BRAKE_ALPHA, 1.0 - np.exp(-dt / np.asarray(p.brake_time_constant_s, float)), "brake lag")
    return rows


def controller_rows(c, n: int):
    """The (n, N_CP) parameter rows of the ECU and its integer flags, by the reference's expressions.

    The part that does not depend on the per-run fields (``rho_override``, ``mu_estimate``) is
    memoised for parameters of plain floats.
    """
    if c.sign_kind not in SIGN_KINDS:
        raise ValueError(f"unknown sign substitute {c.sign_kind!r} (expected 'sgn', 'sat' or 'exp')")
    fixed = c._replace(rho_override=0.0, mu_estimate=0.0)
    m = 1 if _hashable(fixed) else n
    rows = np.empty((n, N_CP))
    rows[:] = _cached_rows(("ecu", fixed, m), lambda: _controller_fixed_rows(fixed, m))
    rows[:, C_RHO_OVERRIDE] = _per_run(c.rho_override, n, "rho_override")
    mu = np.asarray(c.mu_estimate, float)
    rows[:, C_YAW_BOUND_C] = _per_run(0.85 * mu * G, n, "0.85 mu g")                        # eq. 4.6
    rows[:, C_SS_BOUND] = _per_run(ref.side_slip_bound(mu), n, "atan(0.02 mu g)")           # eq. 4.7
    flags = np.zeros(N_FLAGS, np.int64)
    flags[F_SIGN_KIND] = SIGN_KINDS[c.sign_kind]
    flags[F_VARIABLE] = 1 if c.variable_distribution else 0
    flags[F_ZERO_TARGET] = 1 if c.zero_side_slip_target else 0
    rho_chi = np.ascontiguousarray(c.rho_chi, dtype=float)
    rho_values = np.ascontiguousarray(c.rho_values, dtype=float)
    return rows, flags, rho_chi, rho_values


def _controller_fixed_rows(c, n: int) -> np.ndarray:
    """The columns of :func:`controller_rows` that do not depend on rho_override or mu_estimate."""
    rows = np.full((n, N_CP), np.nan)

    def put(col, value, name):
        rows[:, col] = _per_run(value, n, name)

    m, lf, lr, cf, cr = (c.model_mass_kg, c.model_lf_m, c.model_lr_m, c.model_cf_n_per_rad,
                         c.model_cr_n_per_rad)
    wheelbase = lf + lr
    put(C_LF, lf, "model_lf_m")
    put(C_LR, lr, "model_lr_m")
    put(C_WB, wheelbase, "model wheelbase")
    put(C_KU, ref.understeer_coefficient(m, lf, lr, cf, cr), "understeer coefficient")     # eq. 4.4
    put(C_LFM, lf * m, "lf*m")                                                              # eq. 4.5
    put(C_SS_DEN, 2.0 * cr * wheelbase, "2 C_r L")
    put(C_IZZ, c.model_yaw_inertia_kgm2, "model_yaw_inertia_kgm2")
    put(C_STEER_RATIO, c.model_steering_ratio, "model_steering_ratio")
    put(C_RWF_1, 2.0 * (cf + cr), "2(C_f + C_r)")                                           # eq. 4.18
    put(C_RWF_2, 2.0 * (lr * cr - lf * cf), "2(l_r C_r - l_f C_f)")                         # eqs. 4.18, 4.24
    put(C_RWF_3, 2.0 * cf, "2 C_f")
    put(C_RWM_4, 2.0 * (lf ** 2 * cf + lr ** 2 * cr), "2(l_f^2 C_f + l_r^2 C_r)")           # eq. 4.24
    put(C_RWM_5, 2.0 * lf * cf, "2 l_f C_f")
    put(C_YAW_A, c.yaw_alpha, "yaw_alpha")
    put(C_YAW_B, c.yaw_beta, "yaw_beta")
    put(C_YAW_G1, c.yaw_gamma1, "yaw_gamma1")
    put(C_YAW_G2, c.yaw_gamma2, "yaw_gamma2")
    put(C_YAW_K1, c.yaw_k1, "yaw_k1")
    put(C_YAW_K2, c.yaw_k2, "yaw_k2")
    put(C_YAW_AG1, c.yaw_alpha * c.yaw_gamma1, "yaw alpha*gamma1")
    put(C_YAW_BG2, c.yaw_beta * c.yaw_gamma2, "yaw beta*gamma2")
    put(C_YAW_G1M1, c.yaw_gamma1 - 1.0, "yaw gamma1 - 1")
    put(C_YAW_2MG2, 2.0 - c.yaw_gamma2, "yaw 2 - gamma2")
    put(C_SS_HALF_A, 0.5 * c.ss_alpha, "0.5 ss_alpha")
    put(C_SS_C, c.ss_beta / 2.0 ** c.ss_gamma, "ss_beta / 2^ss_gamma")                     # eq. 4.16
    put(C_SS_G, c.ss_gamma, "ss_gamma")
    put(C_SS_K, c.ss_k, "ss_k")
    put(C_SS_B_SQRT2, c.ss_beta / np.sqrt(2.0), "ss_beta / sqrt(2)")                        # eq. 4.17
    put(C_NEG_M, -m, "-model_mass_kg")
    put(C_DYC_A, c.dyc_alpha, "dyc_alpha")
    put(C_DYC_B, c.dyc_beta, "dyc_beta")
    put(C_DYC_G1, c.dyc_gamma1, "dyc_gamma1")
    put(C_DYC_G2, c.dyc_gamma2, "dyc_gamma2")
    put(C_DYC_K1, c.dyc_k1, "dyc_k1")
    put(C_DYC_K2, c.dyc_k2, "dyc_k2")
    put(C_DYC_AG1, c.dyc_alpha * c.dyc_gamma1, "dyc alpha*gamma1")
    put(C_DYC_BG2, c.dyc_beta * c.dyc_gamma2, "dyc beta*gamma2")
    put(C_DYC_G1M1, c.dyc_gamma1 - 1.0, "dyc gamma1 - 1")
    put(C_DYC_2MG2, 2.0 - c.dyc_gamma2, "dyc 2 - gamma2")
    put(C_W1, c.weight_yaw, "weight_yaw")
    put(C_W2, c.weight_side_slip, "weight_side_slip")
    put(C_HALF_B, 0.5 * c.sign_b, "0.5 sign_b")
    put(C_DYC_THRESHOLD, c.dyc_threshold_rad_s, "dyc_threshold_rad_s")
    put(C_MAX_BRAKE, c.max_brake_torque_nm, "max_brake_torque_nm")
    put(C_HALF_TRACK, 0.5 * c.model_track_m, "0.5 model_track_m")                           # eqs. 4.32-4.33
    put(C_UNDER, 2.0 * c.model_wheel_radius_m / c.model_track_m, "2 R_w / d")               # eqs. 4.30-4.31
    put(C_RADIUS, c.model_wheel_radius_m, "model_wheel_radius_m")
    return rows


#: Profiles whose broadcast evaluation (a column of times) gives exactly the bits of their
#: per-step scalar evaluation, which is what the numpy reference calls (checked at every step of
#: a 10 s grid for SwD, SIS and the constant ramp).
_EXACT_PROFILES = (maneuvers.swd_handwheel, maneuvers.sis_handwheel, maneuvers.constant_handwheel,
                   maneuvers.dlc_handwheel)
#: Steps at which any other profile's broadcast table is compared with per-step calls.
_PROBE_STEPS = 64


class _Handwheel:
    """The handwheel table of a batch, chunk by chunk: one broadcast call per chunk, or a call per
    step if the profile does not broadcast a column of times or if its broadcast evaluation is
    not bit-identical to its scalar one at :data:`_PROBE_STEPS` probe steps (the reference calls
    it with a scalar time; the closed loop amplifies a one-bit difference in the steering)."""

    def __init__(self, fn: Callable, n: int, n_steps: int, dt: float):
        self.fn, self.n, self.dt = fn, n, dt
        exact = isinstance(fn, maneuvers.Profile) and fn.fn in _EXACT_PROFILES
        self.vectorised = exact or self._broadcasts_exactly(n_steps)

    def _scalar(self, k):
        return np.broadcast_to(np.asarray(self.fn(k * self.dt), dtype=float), (self.n,))

    def _broadcasts_exactly(self, n_steps):
        probe = np.unique(np.linspace(0, n_steps, min(_PROBE_STEPS, n_steps + 1)).round().astype(np.int64))
        try:
            table = self._table(probe)
        except Exception:  # noqa: BLE001 - a profile written for a scalar time: call it per step
            return False
        want = np.stack([self._scalar(int(k)) for k in probe])
        return bool(np.array_equal(table, want, equal_nan=True))

    def _table(self, ks):
        t = ks * self.dt
        out = np.asarray(self.fn(t[:, None]), dtype=float)
        return np.ascontiguousarray(np.broadcast_to(out, (len(ks), self.n)))

    def chunk(self, k0, k1):
        """Handwheel of steps ``k0 .. k1-1``, shaped (k1 - k0, n)."""
        ks = np.arange(k0, k1)
        if self.vectorised:
            return self._table(ks)
        return np.ascontiguousarray(np.stack([self._scalar(int(k)) for k in ks]))


def simulate_numba(vehicle: veh.VehicleParams, controller, batch, settings,
                   progress: Optional[Callable[[float], None]] = None):
    """Compiled twin of ivdc_bench.simulation.simulate: the same batch, the same Response."""
    dt = settings.dt_s
    n = len(batch.labels)
    n_steps = int(round(batch.t_end_s / dt))
    every = max(1, int(round(1.0 / (settings.output_rate_hz * dt))))
    ctrl_every = 1 if settings.controller_period_s is None else max(1, int(round(settings.controller_period_s / dt)))
    n_out = n_steps // every + 1

    vp = vehicle_rows(vehicle, batch, dt)
    cp, flags, rho_chi, rho_values = controller_rows(controller, n)
    flags[F_HEADING_ON] = 0 if settings.spin_heading_rad is None else 1
    flags[F_TANH] = TANH_NUMPY_SIMD if math_probe()["tanh"] == "numpy-simd" else TANH_LIBM
    sp = np.empty(N_SP)
    sp[S_DT] = dt
    sp[S_CTRL_DT] = dt * ctrl_every
    sp[S_RATE_STEP] = settings.afs_max_rate_rad_s * dt
    sp[S_MAX_ANGLE] = settings.afs_max_angle_rad
    sp[S_SPIN] = settings.spin_side_slip_rad
    sp[S_HEADING] = 0.0 if settings.spin_heading_rad is None else settings.spin_heading_rad
    sp[S_ABORT] = settings.abort_side_slip_rad

    kst = np.zeros((n, N_KSTATE))
    kst[:, :veh.N_STATES] = veh.initial_state(n, batch.initial_speed_mps, vehicle)
    kst[:, K_EVENT_T] = np.nan
    kst[:, K_HEADING0] = kst[:, veh.PSI]
    ist = np.zeros((n, N_ISTATE), np.int64)
    ist[:, I_ALIVE] = 1
    ist[:, I_N_VALID] = n_out
    rec = np.full((N_REC, n, n_out), np.nan)

    handwheel = _Handwheel(batch.handwheel, n, n_steps, dt)
    total = n_steps + 1
    chunk = total if progress is None else max(MIN_CHUNK_STEPS, CHUNK_WORK // max(n, 1))
    k0 = 0
    while k0 < total:
        k1 = min(total, k0 + chunk)
        advance(k0, k1, n_steps, every, ctrl_every, handwheel.chunk(k0, k1), vp, cp, sp, flags,
                rho_chi, rho_values, kst, ist, rec)
        k0 = k1
        if progress is not None:
            progress(min(k0, n_steps) / n_steps if n_steps else 1.0)
        if not ist[:, I_ALIVE].any():
            break

    signals = {"time_s": np.arange(n_out) * every * dt}
    for s, name in enumerate(_RECORDED):
        signals[name] = rec[s]
    outcome = tuple(OUTCOME_CODES[c] for c in ist[:, I_OUTCOME])
    return sim.Response(signals, ist[:, I_N_VALID].copy(), outcome, kst[:, K_EVENT_T].copy(),
                        tuple(batch.labels))


def _check_signal_order():
    if tuple(sim.SIGNALS[1:]) != _RECORDED or (sim.OUTCOME_OK, sim.OUTCOME_SPIN, sim.OUTCOME_DIVERGED) != OUTCOME_CODES:
        raise ImportError("ivdc_bench.fast_loop records other signals than ivdc_bench.simulation.SIGNALS: "
                          "add the new signal to fast_loop._RECORDED and to the record of fast_loop.advance, "
                          "or run with Settings(engine='numpy')")


_check_signal_order()
