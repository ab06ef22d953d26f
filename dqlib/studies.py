"""Robot-level studies: how the disturbance is injected, the base frame, and what a real arm adds.

Section V's disturbance is ``B omega`` with ``B`` eight ones in eq. (3), a
vector in ``R^8``; a six-joint arm can only move its pose along the six
directions its Jacobian spans, so the disturbance has to be mapped onto the
arm somehow.  The injections studied here (the names of the simulators'
``injection=`` keyword) are the joint velocity ``theta'_w = W(theta) omega``:

``"J+B"``
    ``W = J^+ B`` (the book's choice so far): the least-squares joint velocity
    that comes closest to ``vec x' = B omega``.
``"N+Bw"``
    ``W = N^+ B_w``: the same, but closest in the error coordinates,
    ``vec e' = -B_w omega``.
``"twist-base"``
    ``B``'s columns are pure dual quaternions ``xi = w + eps v`` (a twist: six
    components), and the pose moves as ``x' = xi x / 2`` (``w`` the angular
    velocity and ``v`` the velocity of the point at the base origin, both in
    base coordinates); ``W = J^+ vec(xi x / 2)`` realises it exactly because
    ``vec(xi x / 2)`` is tangent to the unit dual quaternions, a space ``J``
    spans away from singularities.
``"twist-tool"``
    ``x' = x xi / 2``: the same twist expressed in the tool frame.
``"joint"``
    ``B`` is ``(n, m)``: ``W = B``, a joint-velocity disturbance.

The functions ending in ``_linearised`` analyse the arm linearised at
``theta_d`` (``q = theta_d + delta``; ``vec e = -N delta + O(delta^2)``), in
the invariant error coordinates of :func:`dqlib.experiment.linearised_arm`::

    e' = -A e - B_eff omega,  A = N (T J)^+ K T J N^+ + (I - N N^+),  B_eff = N W,

with ``N``, ``J``, ``W`` at ``theta_d`` (``A`` has the eigenvalues of the
``6 x 6`` ``N^+ K N`` the arm feels, plus 1 twice on the two directions outside
``range(N)``, which ``B_eff`` never excites).  The simulated studies run the
compiled batched simulators of :mod:`dqlib.closedloop`.
"""

from dataclasses import dataclass, field
import math
import numbers

import numpy as np

from . import algebra
from ._validation import as_array
from .error import disturbance_gain, error_jacobian
from .experiment import INJECTIONS, _check_injection, injection_matrix
from .kinematics import SerialManipulator
from .sampled_data import check_noise_size

__all__ = [
    "INJECTIONS", "SMART5_SIX_JOINT_SPEED_LIMITS", "JOINT_LIMITS_SOURCE", "twist", "TWIST_ONES",
    "injection_matrix", "disturbance_for", "moved_setup", "random_base_frames",
    "linearised_ratio", "linearised_dc_ratio", "linearised_hinf",
    "ratio_constant_linearised", "cancelling_joint_speed", "perturbed_dh", "perturbed_robots",
    "InjectionResult", "SampledRuns", "sampled_batch", "pose_errors", "run_summary", "effort_ratios",
    "nearby_starts", "value_if_robust",
    "frame_study_linearised", "claim", "record",
]


#: Joint-speed limits (rad/s) of the Comau Smart5 Six, a model related to (not the same as) the paper's
#: SMART SiX, from the public MoveIt configuration :data:`JOINT_LIMITS_SOURCE`.
SMART5_SIX_JOINT_SPEED_LIMITS = np.array([2.443, 2.792, 2.967, 7.854, 6.545, 9.6])
JOINT_LIMITS_SOURCE = ("iaslab-unipd/smart5six_moveit_config, config/joint_limits.yaml "
                       "(commit e93e9eb922219843787a031c15e808197b7ea7a7), max_velocity of joint_1 ... joint_6")


def twist(angular, linear):
    """``vec(w + eps v)``: a twist as a pure dual quaternion, ``(8,)``.

    Parameters
    ----------
    angular, linear : array_like, shape (3,)
        Angular velocity (rad/s) and linear velocity (m/s).
    """
    w = as_array(angular, "angular")
    v = as_array(linear, "linear")
    if w.shape != (3,) or v.shape != (3,):
        raise ValueError(f"angular and linear must have shape (3,), got {w.shape}, {v.shape}")
    return np.concatenate([[0.0], w, [0.0], v])


#: The twist with all six components equal to one (1 rad/s about each axis, 1 m/s along each): the
#: geometric reading of "every component of B equal".
TWIST_ONES = twist(np.ones(3), np.ones(3))


def disturbance_for(injection, setup=None, *, matched=True):
    """The ``B`` this module uses for each injection, and its scale.

    ``"J+B"`` and ``"N+Bw"`` use Section V's eight ones.  The physical
    disturbances use :data:`TWIST_ONES` (twists) and ``ones(n)`` (joint), each
    scaled, when ``matched`` is true, so that the joint velocity it injects at
    ``theta_d`` has the same norm as ``J^+ B``'s: the comparison is then about
    the *direction* of the disturbance, not its size (every ratio scales
    linearly with the size).

    Parameters
    ----------
    injection : str
        One of :data:`INJECTIONS`.
    setup : SectionV, optional
        Default :func:`dqlib.experiment.section_v`.
    matched : bool
        Scale the physical disturbances to ``J^+ B``'s joint-velocity norm at ``theta_d``.

    Returns
    -------
    B : numpy.ndarray, shape (8, 1) or (n, 1)
    scale : float
        The factor applied to the unit disturbance (1 for ``"J+B"``, ``"N+Bw"``
        and when ``matched`` is false).
    """
    from .experiment import section_v

    _check_injection(injection)
    s = section_v() if setup is None else setup
    if injection in ("J+B", "N+Bw"):
        return np.asarray(s.B, dtype=float).reshape(8, -1), 1.0
    unit = np.ones((s.robot.dof, 1)) if injection == "joint" else TWIST_ONES[:, None]
    if not matched:
        return unit, 1.0
    reference = np.linalg.norm(injection_matrix(s.robot, s.q_desired, s.x_d, s.B, "J+B"))
    scale = reference / np.linalg.norm(injection_matrix(s.robot, s.q_desired, s.x_d, unit, injection))
    return scale * unit, float(scale)


def moved_setup(base, setup=None, *, move_B=False):
    """Section V in a moved base frame ``y``: the same arm and joints, ``x_d' = y x_d``.

    ``B`` stays eight ones *in the new frame* (``move_B=False``: the paper's
    prescription applied in whatever frame one models in) or is the same
    disturbance seen from the new frame, ``B' = H+(y) B`` (``move_B=True``).

    Parameters
    ----------
    base : array_like, shape (8,)
        The frame ``y``.
    setup : SectionV, optional
        Default :func:`dqlib.experiment.section_v`.
    move_B : bool
        See above.

    Returns
    -------
    dict
        ``robot`` (base ``y``), ``x_d``, ``B``, ``Bw = H-(x_d') C8 B'``.
    """
    from .experiment import section_v

    s = section_v() if setup is None else setup
    y = algebra.normalize(as_array(base, "base", last_dim=8))
    r = s.robot
    robot = SerialManipulator(np.array([r.theta, r.d, r.a, r.alpha, r.joint_types]), convention=r.convention,
                              base=algebra.mul(y, r.base), effector=r.effector, name=r.name + ", moved base")
    x_d = algebra.mul(y, s.x_d)
    B = algebra.hamiplus8(y) @ s.B if move_B else np.asarray(s.B, dtype=float)
    return {"robot": robot, "x_d": x_d, "B": B, "Bw": disturbance_gain(x_d, B), "q_desired": s.q_desired,
            "q_init": s.q_init, "base": y}


def random_base_frames(n, seed, translation_scale=0.5):
    """``n`` seeded random base frames (:func:`dqlib.random_unit`, uniform rotations, translations N(0, scale^2)).

    Parameters
    ----------
    n : int
        Number of frames, >= 1.
    seed : int
        Seed of ``numpy.random.default_rng``.
    translation_scale : float
        Standard deviation of each translation coordinate (m).
    """
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be a positive integer, got {n!r}")
    return algebra.random_unit(np.random.default_rng(seed), size=int(n), translation_scale=translation_scale)


# --- the arm linearised at theta_d: dqlib.experiment.linearised_arm, analysed -----------------------------

def linearised_dc_ratio(arm):
    """``||A^-1 B_eff||_2``: the quasi-static gain from ``omega`` to ``vec e``.

    For a disturbance far below the loop's bandwidth (5 rad/s against
    thousands), ``vec e(t) = -A^-1 B_eff omega(t)`` up to a relative error of
    order ``(5 / lambda_min)^2``, so for one disturbance column this is the
    paper's ratio ``int ||e|| / int |omega|`` and the L2 gain.

    Parameters
    ----------
    arm : tuple (A, B_eff)
        From :func:`dqlib.experiment.linearised_arm` (``e' = -A e - B_eff omega``).
    """
    A, B_eff = arm
    return float(np.linalg.norm(np.linalg.solve(A, B_eff), 2))


def linearised_ratio(arm, amplitude=1.1, frequency=5.0, t1=10.0, n_log=400, dt=1e-3):
    """The paper's ratio ``int_0^t1 ||e|| / int_0^t1 |omega|`` of the linearised arm from zero initial state.

    Exact solution (eigendecomposition of ``A`` plus the particular solution
    of the cosine), sampled on a grid that resolves the transient
    (log-spaced from 1e-7 s) and then every ``dt``; trapezoid rule.

    Parameters
    ----------
    arm : tuple (A, B_eff)
        From :func:`dqlib.experiment.linearised_arm` (``e' = -A e - B_eff omega``).
    amplitude, frequency : float
        ``omega = amplitude cos(frequency t)``.
    t1 : float
        Horizon (s).
    n_log : int
        Log-spaced samples of the transient.
    dt : float
        Uniform sample spacing after it (s).
    """
    from .metrics import noise_to_error_ratio
    from .simulation import error_model_exact

    A, B_eff = arm
    t = np.unique(np.concatenate([[0.0], np.geomspace(1e-7, 0.1, n_log), np.arange(0.0, t1 + dt / 2, dt)]))
    e = error_model_exact(A, B_eff, amplitude, frequency, t, np.zeros(A.shape[0]))
    w = np.outer(amplitude * np.cos(frequency * t), np.ones(B_eff.shape[1]))
    return noise_to_error_ratio(t, e, w)


def linearised_hinf(arm, n_freq=2000):
    """H-infinity norm of ``(sI + A)^-1 B_eff`` (frequency sweep, 1e-3 to 1e3 times the fastest mode).

    Parameters
    ----------
    arm : tuple (A, B_eff)
        From :func:`dqlib.experiment.linearised_arm` (``e' = -A e - B_eff omega``).
    n_freq : int
        Number of frequencies of the sweep.
    """
    A, B_eff = arm
    lam = np.linalg.eigvals(A)
    if np.any(lam.real <= 0):
        return math.inf
    rho = float(np.abs(lam).max())
    ws = np.concatenate([[0.0], np.logspace(-3, np.log10(1e3 * rho), n_freq)])
    I = np.eye(A.shape[0])
    return float(max(np.linalg.norm(np.linalg.solve(1j * w * I + A, B_eff), 2) for w in ws))


def ratio_constant_linearised(injection="J+B", *, base=None, move_B=False, alpha=None):
    """``c`` in ``ratio = c / alpha`` for Corollary 1 on the arm linearised at ``theta_d``.

    Corollary 1's gain is proportional to ``alpha`` (eq. (14)), so ``A`` is
    too and the quasi-static ratio is exactly ``c / alpha`` with ``c = alpha
    ||A(alpha)^-1 B_eff||`` (``A``, ``B_eff`` from :func:`dqlib.experiment.linearised_arm`).

    Parameters
    ----------
    injection : str
        One of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        A base frame (:func:`moved_setup`).
    move_B : bool
        See :func:`moved_setup`.
    alpha : float, optional
        Default :data:`dqlib.experiment.ALPHA`.

    Returns
    -------
    dict
        ``c`` (quasi-static), ``c_hinf`` (``alpha`` times the linearised
        H-infinity norm), ``alpha_for_0.0013 = c / 0.0013``,
        ``gamma_violation_alpha = c_hinf / gamma`` (below it the linearised arm's
        attenuation exceeds ``gamma``), ``W_norm`` (of the injected joint velocity ``W`` at ``theta_d``), ``arm``
        (``(A, B_eff)``), ``alpha``.
    """
    from .designs import closed_form_gain
    from .experiment import ALPHA, GAMMA, linearised_arm, section_v

    s = section_v()
    a = ALPHA if alpha is None else alpha
    if base is None:
        robot, x_d, B8, Bw = s.robot, s.x_d, s.B, s.Bw
    else:
        m = moved_setup(base, s, move_B=move_B)
        robot, x_d, B8, Bw = m["robot"], m["x_d"], m["B"], m["Bw"]
    B_inj = B8 if injection in ("J+B", "N+Bw") else disturbance_for(injection, s)[0]
    W = injection_matrix(robot, s.q_desired, x_d, B_inj, injection)
    design = closed_form_gain(Bw, GAMMA, a)
    arm = linearised_arm(design.K, injection=injection, base=base, B=B_inj)
    c = a * linearised_dc_ratio(arm)
    c_hinf = a * linearised_hinf(arm)
    return {"c": c, "c_hinf": c_hinf, "alpha_for_0.0013": c / 0.0013, "gamma_violation_alpha": c_hinf / GAMMA,
            "W_norm": float(np.linalg.norm(W)), "arm": arm, "alpha": a}


def cancelling_joint_speed(injection="J+B", setup=None, amplitude=None):
    """Peak joint speeds (rad/s, per joint) the arm needs to cancel the disturbance at ``theta_d``.

    Holding ``x_m = x_d`` against ``theta'_w = W omega`` needs ``theta'_c =
    -W omega``; with ``omega = a cos(5 t)`` its peak per joint is ``a |W|``.

    Parameters
    ----------
    injection : str
        One of :data:`INJECTIONS`.
    setup : SectionV, optional
        Default :func:`dqlib.experiment.section_v`.
    amplitude : float, optional
        Default the Section V amplitude 1.1.
    """
    from .experiment import DISTURBANCE_AMPLITUDE, section_v

    s = section_v() if setup is None else setup
    a = DISTURBANCE_AMPLITUDE if amplitude is None else amplitude
    B, _ = disturbance_for(injection, s)
    W = injection_matrix(s.robot, s.q_desired, s.x_d, B, injection)
    return a * np.abs(W[:, 0])


# --- model error ------------------------------------------------------------------------------

def perturbed_dh(robot, rng, *, length_sd=1e-3, angle_sd=np.deg2rad(0.1)):
    """One calibration error: ``d`` and ``a`` plus N(0, length_sd^2) (metres), ``theta`` offsets and
    ``alpha`` plus N(0, angle_sd^2) (radians).  Returns the perturbed table rows (theta, d, a, alpha).

    Parameters
    ----------
    robot : SerialManipulator
    rng : numpy.random.Generator
    length_sd : float
        Standard deviation of the length errors (m), >= 0.
    angle_sd : float
        Standard deviation of the angle errors (rad), >= 0.
    """
    length_sd = check_noise_size(length_sd, "length_sd")
    angle_sd = check_noise_size(angle_sd, "angle_sd")
    n = robot.dof
    return (robot.theta + angle_sd * rng.standard_normal(n), robot.d + length_sd * rng.standard_normal(n),
            robot.a + length_sd * rng.standard_normal(n), robot.alpha + angle_sd * rng.standard_normal(n))


def perturbed_robots(robot, n, seed, *, length_sd=1e-3, angle_sd=np.deg2rad(0.1)):
    """``n`` seeded copies of ``robot`` with calibration errors (:func:`perturbed_dh`): the controller's model.

    Parameters
    ----------
    robot : SerialManipulator
    n : int
        Number of copies.
    seed : int
        Seed of ``numpy.random.default_rng``.
    length_sd, angle_sd : float
        As for :func:`perturbed_dh`.
    """
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(int(n)):
        theta, d, a, alpha = perturbed_dh(robot, rng, length_sd=length_sd, angle_sd=angle_sd)
        out.append(SerialManipulator(np.array([theta, d, a, alpha, robot.joint_types]), convention=robot.convention,
                                     base=robot.base, effector=robot.effector, name=robot.name + ", perturbed"))
    return out


@dataclass(frozen=True, eq=False)
class InjectionResult:
    """The robot-level numbers of one injection (page 12).

    Parameters
    ----------
    injection : str
        One of :data:`INJECTIONS`.
    c_linearised, c_simulated : float
        ``c`` of ratio ``= c / alpha`` on the linearised and on the simulated arm.
    alpha_for_ratio, gamma_violation_alpha : float
        The ``alpha`` giving the paper's ratio, and the one below which the attenuation exceeds ``gamma``.
    effort : dict
        Effort comparisons (:func:`effort_ratios`).
    """

    injection: str
    c_linearised: float
    c_simulated: float = None
    alpha_for_ratio: float = None
    gamma_violation_alpha: float = None
    effort: dict = field(default_factory=dict)


# --- the ledger -------------------------------------------------------------------------------------

def claim(id, quantity, our_value, *, model, note, paper_section="beyond", status="beyond the paper",
          paper_value=None, tolerance=None, alpha=None, choice=None):
    """One ledger entry with every field of the agreed schema (``choice`` included).

    Parameters
    ----------
    id, quantity, our_value, model, note, paper_section, status, paper_value, tolerance, alpha, choice
        The ledger fields (see :mod:`dqlib.ledger`).
    """
    return dict(id=id, paper_section=paper_section, quantity=quantity, paper_value=paper_value,
                our_value=our_value, tolerance=tolerance, status=status, model=model, alpha=alpha, note=note,
                choice=choice)


def record(claims):
    """Record ``claims`` in the ledger with :func:`dqlib.ledger.record_claims`.

    Parameters
    ----------
    claims : list of dict
        From :func:`claim`.

    Returns
    -------
    list of dict
        The entries written.
    """
    from .ledger import record_claims

    return record_claims(claims)


# --- page 12: injections and base frames -------------------------------------------------------------

def frame_study_linearised(frames, *, alpha=None, injection="J+B", move_B=False, setup=None):
    """``c`` (ratio ``= c / alpha``) of Corollary 1 on the arm linearised at ``theta_d``, in each base frame.

    In the frame ``y`` the arm's pose and Jacobian are ``y x`` and ``H+(y) J`` (the same joints), so
    ``N = H-(y x_d) C8 H+(y) J`` is the original ``N`` (Section IV-A) and only the disturbance and the
    design change: ``B`` is eight ones in the new frame (``move_B=False``, :mod:`dqlib.experiment`'s convention) or the same
    physical disturbance ``H+(y) B`` (``move_B=True``, then ``B_w`` and the design do not change and only
    the injection can; a base-frame twist is then ``Ad(y) xi = y xi y*``); ``B_w = H-(y x_d) C8 B``, ``K`` Corollary 1's gain for it, ``W`` the injection at
    ``theta_d`` in that frame.  ``c = alpha ||N (N^+ K N)^-1 W||`` (:func:`linearised_dc_ratio`).

    Parameters
    ----------
    frames : array_like, shape (F, 8)
        Unit dual quaternions (:func:`random_base_frames`).
    alpha : float, optional
        Default :data:`dqlib.experiment.ALPHA`; ``c`` does not depend on it (the gain is linear in alpha).
    injection : {"J+B", "N+Bw", "twist-base", "twist-tool"}
    move_B : bool
    setup : SectionV, optional
        Default :func:`dqlib.experiment.section_v`.

    Returns
    -------
    numpy.ndarray, shape (F,)
    """
    from .designs import closed_form_gain
    from .experiment import ALPHA, GAMMA, section_v

    s = section_v() if setup is None else setup
    a = ALPHA if alpha is None else float(alpha)
    if injection == "joint":
        raise ValueError("a joint-velocity disturbance does not depend on the base frame")
    _check_injection(injection)
    frames = algebra.normalize(as_array(frames, "frames", last_dim=8).reshape(-1, 8))
    x0, J0 = s.robot.fkm_and_jacobian(np.asarray(s.q_desired, dtype=float))
    N = error_jacobian(s.x_d, J0)
    Np = np.linalg.pinv(N)
    B0 = np.asarray(s.B, dtype=float).reshape(8, -1)
    B_twist = None if injection in ("J+B", "N+Bw") else TWIST_ONES[:, None]
    out = np.empty(frames.shape[0])
    for i, y in enumerate(frames):
        x_d = algebra.mul(y, s.x_d)
        J = algebra.hamiplus8(y) @ J0
        B = algebra.hamiplus8(y) @ B0 if move_B else B0
        Bw = disturbance_gain(x_d, B)
        K = closed_form_gain(Bw, GAMMA, a).K
        if injection == "J+B":
            W = np.linalg.pinv(J) @ B
        elif injection == "N+Bw":
            W = Np @ Bw
        elif injection == "twist-base":
            # the same physical twist seen from the new frame is Ad(y) xi = y xi y*
            xi = algebra.hamiplus8(y) @ algebra.haminus8(algebra.conj(y)) @ B_twist if move_B else B_twist
            W = np.linalg.pinv(J) @ (0.5 * algebra.haminus8(x_d) @ xi)
        else:
            W = np.linalg.pinv(J) @ (0.5 * algebra.hamiplus8(x_d) @ B_twist)
        out[i] = a * np.linalg.norm(N @ np.linalg.solve(Np @ K @ N, W), 2)
    return out


def effort_ratios(t, theta_dot_corollary, theta_dot_baseline, *, transient=0.05):
    """Fig. 4's comparisons: the baseline's effort over Corollary 1's, four ways.

    Parameters
    ----------
    t : array_like, shape (T,)
    theta_dot_corollary, theta_dot_baseline : array_like, shape (T, n)
        The two commands.
    transient : float
        Length (s) of the window of ``largest_pointwise``.

    Returns
    -------
    dict
        ``peak`` (ratio of the peaks of ``||theta'||``), ``largest_pointwise`` (largest ratio at one time within
        the first ``transient`` seconds, where both efforts are large), ``integral`` (of ``||theta'||``),
        ``energy`` (of ``||theta'||^2``).
    """
    t = as_array(t, "t")
    a = np.linalg.norm(as_array(theta_dot_corollary, "theta_dot_corollary"), axis=-1)
    b = np.linalg.norm(as_array(theta_dot_baseline, "theta_dot_baseline"), axis=-1)
    trap = lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))
    early = (t <= transient) & (a > 0)
    return {"peak": float(b.max() / a.max()), "largest_pointwise": float(np.max(b[early] / a[early])),
            "integral": trap(b) / trap(a), "energy": trap(b**2) / trap(a**2)}


@dataclass(frozen=True, eq=False)
class SampledRuns:
    """Sampled runs stacked on a leading axis.

    Parameters
    ----------
    t : numpy.ndarray, shape (T,)
    q : numpy.ndarray, shape (N, T, n)
    e : numpy.ndarray, shape (N, T, 8)
    theta_dot : numpy.ndarray, shape (N, T, n)
        The applied commands.
    diverged : numpy.ndarray
        Indices of the runs that diverged.
    backend : str
        Which simulator ran them.
    x : numpy.ndarray, shape (N, T, 8)
        The true poses (None unless asked for with ``store``).
    """

    t: np.ndarray
    q: np.ndarray
    e: np.ndarray
    theta_dot: np.ndarray
    diverged: np.ndarray
    backend: str
    x: np.ndarray = None


def sampled_batch(robot, controllers, q0, x_d, B, omega, *, h, t1, delay=0, joint_speed_limit=None,
                  injection="J+B", model_robot=None, encoder_noise=0.0, seed=None, store=("e", "theta_dot")):
    """Sampled-data runs of the arm with :func:`dqlib.closedloop.simulate_sampled_batch` (Euler hold).

    One controller with a stack of ``q0`` (N, n) is repeated for the N runs.  Bad input (``h <= 0``, a
    negative or non-integer ``delay``, limits ``<= 0``, a non-finite or negative ``encoder_noise``) raises
    ``ValueError`` before anything runs.

    Parameters
    ----------
    robot, controllers, q0, x_d, B, omega, h, t1, delay, joint_speed_limit, injection, model_robot, encoder_noise, seed
        As for :func:`dqlib.closedloop.simulate_sampled_batch`.
    store : tuple of str
        Which of ``"x", "e", "theta_dot"`` to keep (what is not kept is None; memory is
        ``8 N T`` bytes per number stored per sample).

    Returns
    -------
    SampledRuns
    """
    from .closedloop import simulate_sampled_batch

    # h, t1, delay, the limits and the noise are checked once, by simulate_sampled_batch itself
    q0_arr = np.asarray(q0, dtype=float)
    if q0_arr.ndim == 2 and not isinstance(controllers, (list, tuple)) and np.ndim(controllers) != 3:
        controllers = [controllers] * q0_arr.shape[0]     # stack explicitly: N is then unambiguous
    run = simulate_sampled_batch(robot, controllers, q0, x_d, B, omega, h=h, t1=t1, delay=delay,
                                 joint_speed_limit=joint_speed_limit, model_robot=model_robot,
                                 encoder_noise=encoder_noise, seed=seed, injection=injection, store=store)
    return SampledRuns(t=run.t, q=run.q, e=run.e, theta_dot=run.theta_dot, diverged=run.info["diverged"],
                       backend="dqlib.closedloop.simulate_sampled_batch", x=run.x)


def pose_errors(x, x_d):
    """Position error (m) and rotation error (rad) of poses ``x`` (..., 8) from ``x_d``.

    ``||p_d - p_m||`` and the angle of ``r_m* r_d`` (in ``[0, pi]``, either sign of the double cover).

    Parameters
    ----------
    x : array_like, shape (..., 8)
    x_d : array_like, shape (8,)
    """
    x = np.asarray(x, dtype=float)
    p = algebra._translation(x) - algebra._translation(np.broadcast_to(x_d, x.shape))
    r = algebra._qmul(x[..., :4] * np.array([1.0, -1, -1, -1]), np.broadcast_to(np.asarray(x_d)[:4], x[..., :4].shape))
    angle = 2 * np.arccos(np.clip(np.abs(r[..., 0]), 0.0, 1.0))
    return np.linalg.norm(p, axis=-1), angle


def run_summary(t, e, x, x_d, omega, *, window=None, settled=0.1):
    """What pages 15 and 16 report of a stack of runs: ratio, final pose error, and whether each settled.

    Parameters
    ----------
    t : array_like, shape (T,)
        Times.
    e : array_like, shape (N, T, 8)
        Invariant error of each run (non-finite where a run diverged).
    x : array_like, shape (N, T, 8)
        True poses.
    x_d : array_like, shape (8,)
        The target.
    omega : array_like, shape (T, m)
        The disturbance on ``t`` (for the ratio, :func:`dqlib.metrics.noise_to_error_ratios`).
    window : float, optional
        Length (s) of the final window over which the pose errors are maximised (the whole run
        if None).
    settled : float
        A run is ``stable`` when it stays finite and ``||vec e|| < settled`` over the window.

    Returns
    -------
    dict
        ``ratio`` (N,) (``inf`` for a run with a non-finite error), ``pos_mm`` and ``rot_deg`` (N,) (largest
        position and rotation error in the window; ``inf`` for a run whose pose is not finite there),
        ``stable`` (N,) bool.
    """
    from .metrics import noise_to_error_ratios

    t = np.asarray(t, dtype=float)
    e = np.asarray(e, dtype=float)
    last = t >= (t[-1] - window if window is not None else t[0])
    finite = np.all(np.isfinite(e), axis=(1, 2))
    tail = np.linalg.norm(np.where(np.isfinite(e[:, last]), e[:, last], np.inf), axis=2).max(axis=1)
    stable = finite & (tail < settled)
    ratio = noise_to_error_ratios(t, e, omega)
    xs = np.asarray(x, dtype=float)[:, last]
    ok = np.all(np.isfinite(xs), axis=(1, 2))
    dp, ang = pose_errors(np.where(ok[:, None, None], xs, np.asarray(x_d, dtype=float)), x_d)
    pos, rot = np.where(ok, 1e3 * dp.max(axis=1), np.inf), np.where(ok, np.degrees(ang.max(axis=1)), np.inf)
    return dict(ratio=ratio, pos_mm=pos, rot_deg=rot, stable=stable)


#: Size (rad) of the start perturbations :func:`nearby_starts` adds: far below any physical meaning, far above
#: round-off, so that a run that amplifies round-off shows it.
NEARBY = 1e-10


def nearby_starts(q0, copies=3, seed=0):
    """``q0`` and ``copies - 1`` starts within :data:`NEARBY` rad of it (seeded), stacked (copies, n).

    A sampled loop with a violent transient (a period-``h`` jump of ``h`` times thousands of rad/s)
    or a saturated arm that cannot hold its target amplifies the last digit of the arithmetic, so
    that its peaks and ratios differ between machines.  Running the same case from these starts
    tells such a result apart from a reproducible one (:func:`value_if_robust`).

    Parameters
    ----------
    q0 : array_like, shape (n,)
    copies : int
        Number of starts, >= 2.
    seed : int
    """
    q0 = np.asarray(q0, dtype=float)
    if q0.ndim != 1 or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0 must be a finite (n,) vector of joint angles, got shape {q0.shape}")
    if not (isinstance(copies, numbers.Integral) and copies >= 2):
        raise ValueError(f"copies must be an integer >= 2 (one start and at least one neighbour), got {copies!r}")
    rng = np.random.default_rng(seed)
    out = np.tile(q0, (copies, 1))
    out[1:] += NEARBY * rng.standard_normal((copies - 1, q0.size))
    return out


def value_if_robust(values, rtol=1e-6):
    """The first of ``values`` (one per start of :func:`nearby_starts`) if they agree to ``rtol``, else None.

    Parameters
    ----------
    values : array_like, shape (copies,)
        The same quantity from runs started within :data:`NEARBY` rad of each other.
    rtol : float
        Agreement needed, relative to the largest magnitude (infinite values must all be equal).
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size < 2:
        raise ValueError(f"values must hold one value per start (at least 2), got shape {v.shape}")
    if np.any(np.isnan(v)):
        return None
    if np.any(np.isinf(v)):
        return float(v[0]) if np.all(v == v[0]) else None
    scale = np.abs(v).max()
    return float(v[0]) if v.max() - v.min() <= rtol * scale else None
