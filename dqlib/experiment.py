"""The experiment of Section V, defined once: constants, runs and analyses.

Every page of the book that needs a Section V number gets it from here, so
no page reads another page's output.  Pure functions are cached with
:func:`functools.lru_cache`: one kernel computes a run or a root once, however
many cells use it.

The setup
---------
The Comau SMART SiX goes from ``theta_init`` to the pose ``x_d`` while the
disturbance ``omega(t) = 1.1 cos(5 t)`` acts through ``B``, with the
attenuation level ``gamma = 0.002`` and runs of ``T1 = 10 s``.  The paper
prints ``B = [1 1 1 1 1 1 1]^T``: seven entries, but ``B`` maps the scalar
disturbance into ``R^8`` (eq. (3)), so it must have eight.  We read it as
eight ones, as the authors' 2013 C++ example did.

Conventions
-----------
*alpha.*  ``corollary1_design(alpha)`` is eq. (14): the gain is linear in
``alpha`` (``K(alpha) = alpha K(1)``).  Theorem 2 is stated with
``C_ARE = alpha I`` but Corollary 1's proof solves ``sigma P P = alpha^2 I``;
:func:`theorem2_design` therefore takes ``c_are`` (the ARE's ``C_ARE / I``)
and defaults to ``ALPHA**2``, so that ``theorem2_design(M="sigma_hat")`` *is*
``corollary1_design(ALPHA)``: the two designs compared at one ``alpha``.

*Models.*  ``model="error"`` is eq. (8) closed with ``N N^+ = I``
(``e' = -K e - B_w omega``, exact solution); ``model="robot"`` is the arm in
the loop (the compiled :func:`dqlib.closedloop.simulate_robot_fast`, checked
against the reference :func:`dqlib.simulate_robot` in the tests);
``model="linearised"`` is the arm linearised at ``theta_d`` in the invariant
error coordinates, ``e' = -A e - B_eff omega`` (:func:`linearised_arm`).

*Injections* (how ``B omega`` reaches a six-joint arm; the contract's SIM
section): ``"J+B"`` (``theta'_w = J^+ B omega``, the default), ``"N+Bw"``
(``N^+ B_w omega``), ``"twist-base"`` (``x' = 0.5 xi x``, ``xi`` the columns of
``B``, pure), ``"twist-tool"`` (``x' = 0.5 x xi``), ``"joint"``
(``theta'_w = B omega``, ``B`` of shape ``(n, m)``).  The robot and the
linearised models implement all five; the error model has ``"J+B"`` and
``"N+Bw"`` (both give ``B_w = H-(x_d) C8 B`` there).

*Base frames.*  ``base=y`` moves the robot's base by the unit dual quaternion
``y``: ``x_init``, ``x_d`` become ``y x_init``, ``y x_d``, and ``B`` stays the
printed column of ones, now read in the moved frame (``B`` is not a geometric
object; that is the point of the frame study).  ``B_w`` and hence every
design are recomputed in that frame.

*The ratio.*  ``noise_to_error_ratio`` is the paper's
``int ||vec e|| dt / int |omega| dt`` over ``[0, T1]`` from zero initial
error (the robot started at ``theta_d``), on :func:`time_grid`.
"""

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from . import algebra, output
from ._validation import as_disturbance_matrix
from .closedloop import simulate_robot_fast
from .controllers import as_controller
from .designs import are_gain, closed_form_gain, lmi_gain, sigma_hat
from .error import disturbance_gain, error_jacobian, invariant_error
from .kinematics import SerialManipulator
from .robots import THETA_DESIRED_DEG, THETA_INIT_DEG, comau_smart_six

__all__ = [
    "GAMMA", "ALPHA", "T1", "DT", "DISTURBANCE_AMPLITUDE", "DISTURBANCE_FREQUENCY", "PAPER_RATIO", "B",
    "THETA_INIT_DEG", "THETA_DESIRED_DEG", "INJECTIONS", "MODELS", "CPP_EXAMPLE", "CPP_EXAMPLE_ALPHA",
    "RELATED_JOINT_SPEED_LIMITS", "RELATED_JOINT_SPEED_LIMITS_SOURCE",
    "SectionV", "section_v", "CosineDisturbance", "time_grid", "transient_time_grid",
    "corollary1_design", "corollary1_gain", "theorem1_design", "theorem2_design", "run", "corollary1_run",
    "baseline_run", "noise_to_error_ratio_of", "corollary1_ratio", "baseline_ratio", "alpha_for_ratio",
    "matched_baseline_gain", "injection_matrix", "disturbance_map", "linearised_arm", "ratio_constant", "gamma_violation_alpha",
    "effort_measures", "scale_to_ratio", "theorem1_as_theorem2", "invariance_check", "trivial_lmi_certificate", "scaled_lmi_max_eig",
    "run_error_model", "run_robot_model",
]

#: The prescribed attenuation level of Section V.
GAMMA = 0.002
#: The paper never states alpha (eq. (14) holds "for any alpha > 1").  The
#: book uses 2.37: the robot run of Section V from zero initial error (J^+ B
#: injection, the printed base frame) gives the paper's ratio 0.0013 at
#: alpha = 2.371 (:func:`alpha_for_ratio`).  It is a calibrated value.
ALPHA = 2.37
#: The span of every run, seconds (the paper gives none).
T1 = 10.0
#: Output step of the ratio runs, seconds.
DT = 1e-3
DISTURBANCE_AMPLITUDE = 1.1
DISTURBANCE_FREQUENCY = 5.0
#: The noise-to-error ratio Section V reports for Corollary 1.
PAPER_RATIO = 0.0013
#: The paper's B, read as eight ones (one disturbance column).
B = np.ones((8, 1))
B.setflags(write=False)

INJECTIONS = ("J+B", "N+Bw", "twist-base", "twist-tool", "joint")
MODELS = ("error", "robot", "linearised")

#: The authors' group's 2013 C++ H-infinity example (not the paper's run).
CPP_EXAMPLE = ("dqrobotics/cpp, trunk/C++/examples/schunk_hinfinitycontrol_example.cpp at commit ddecfcb "
               "(a 7-joint Schunk arm, B = eight ones)")
CPP_EXAMPLE_ALPHA = 2.0

#: Joint speed limits [rad/s] of a *related* arm, the Comau Smart5 Six, from a public MoveIt configuration
#: (not the SMART SiX of the paper; no limits of that arm are at hand).
RELATED_JOINT_SPEED_LIMITS = np.array([2.443, 2.792, 2.967, 7.854, 6.545, 9.6])
RELATED_JOINT_SPEED_LIMITS.setflags(write=False)
RELATED_JOINT_SPEED_LIMITS_SOURCE = ("iaslab-unipd/smart5six_moveit_config, config/joint_limits.yaml at commit "
                                     "e93e9eb (Comau Smart5 Six)")


@dataclass(frozen=True)
class CosineDisturbance:
    """``omega(t) = amplitude cos(frequency t)`` as a callable ``t -> (1,)`` array.

    Parameters
    ----------
    amplitude : float
    frequency : float
        Angular frequency, rad/s.
    """

    amplitude: float
    frequency: float

    def __call__(self, t):
        """The disturbance at time ``t``.

        Parameters
        ----------
        t : float

        Returns
        -------
        numpy.ndarray, shape (1,)
        """
        return np.array([self.amplitude * np.cos(self.frequency * t)])


@dataclass(frozen=True, eq=False)
class SectionV:
    """The Section V setup in one base frame.  See :func:`section_v`.

    Parameters
    ----------
    robot : SerialManipulator
    q_init, q_desired : numpy.ndarray, shape (6,)
        Joint angles of ``x_init`` and ``x_d`` [rad].
    x_init, x_d : numpy.ndarray, shape (8,)
    B : numpy.ndarray, shape (8, 1)
    Bw : numpy.ndarray, shape (8, 1)
        ``H-(x_d) C8 B``.
    gamma : float
    omega : CosineDisturbance
    disturbance_amplitude, disturbance_frequency : float
    base : numpy.ndarray, shape (8,)
        The base frame (identity for the printed one).
    """

    robot: SerialManipulator
    q_init: np.ndarray
    q_desired: np.ndarray
    x_init: np.ndarray
    x_d: np.ndarray
    B: np.ndarray
    Bw: np.ndarray
    gamma: float
    omega: Callable
    disturbance_amplitude: float
    disturbance_frequency: float
    base: np.ndarray


def _frozen(a):
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _base_key(base):
    if base is None:
        return None
    y = np.asarray(base, dtype=float)
    if y.shape != (8,):
        raise ValueError(f"base must be a unit dual quaternion of shape (8,), got {y.shape}")
    return tuple(float(v) for v in y)


def section_v(base=None):
    """The experiment of Section V, optionally in a moved base frame.

    Parameters
    ----------
    base : array_like, shape (8,), optional
        Unit dual quaternion ``y`` of the new base frame (see the module notes).

    Returns
    -------
    SectionV
        ``robot`` (:func:`~dqlib.robots.comau_smart_six`, moved by ``base``),
        ``q_init``/``q_desired`` (radians), ``x_init = fkm(q_init)``,
        ``x_d = fkm(q_desired)``, ``B`` (8 x 1 ones), ``Bw = H-(x_d) C8 B``
        (eq. (8)), ``gamma``, ``omega`` (``t -> [1.1 cos 5t]``), the
        disturbance's amplitude and frequency, and ``base`` (identity if not given).
        Arrays are read-only (the object is cached and shared).
    """
    return _section_v(_base_key(base))


@lru_cache(maxsize=None)
def _section_v(key):
    robot = comau_smart_six()
    y = np.array([1.0, 0, 0, 0, 0, 0, 0, 0]) if key is None else algebra.normalize(np.array(key))
    if key is not None:
        robot = robot.with_base(y)
    q_init = np.deg2rad(THETA_INIT_DEG)
    q_desired = np.deg2rad(THETA_DESIRED_DEG)
    x_init = robot.fkm(q_init)
    x_d = robot.fkm(q_desired)
    return SectionV(
        robot=robot, q_init=_frozen(q_init), q_desired=_frozen(q_desired), x_init=_frozen(x_init),
        x_d=_frozen(x_d), B=B, Bw=_frozen(disturbance_gain(x_d, B)), gamma=GAMMA,
        omega=CosineDisturbance(DISTURBANCE_AMPLITUDE, DISTURBANCE_FREQUENCY),
        disturbance_amplitude=DISTURBANCE_AMPLITUDE, disturbance_frequency=DISTURBANCE_FREQUENCY,
        base=_frozen(y),
    )


def time_grid(t1=T1, dt=DT):
    """Output times ``0, dt, ..., t1`` of the ratio runs.

    Parameters
    ----------
    t1 : float
        End time, seconds.
    dt : float
        Output step, seconds.

    Returns
    -------
    numpy.ndarray
    """
    return np.linspace(0.0, t1, int(round(t1 / dt)) + 1)


def transient_time_grid(t1=T1, *, first=1e-6, split=0.1, n_log=400, dt=0.01):
    """Output times that resolve a millisecond transient and a run of seconds.

    ``0``, then ``n_log`` log-spaced times from ``first`` to ``split``, then a
    uniform step ``dt`` up to ``t1``: about ``n_log + (t1 - split)/dt`` samples
    instead of the ``t1/first`` a uniform grid would need.

    Parameters
    ----------
    t1 : float
        End time, seconds.
    first : float
        First positive output time.
    split : float
        End of the log-spaced part.
    n_log : int
        Number of log-spaced times.
    dt : float
        Output step, seconds.

    Returns
    -------
    numpy.ndarray
    """
    if not 0 < first < split < t1 or n_log < 2 or not 0 < dt <= t1 - split:
        raise ValueError(f"need 0 < first < split < t1, n_log >= 2 and 0 < dt <= t1 - split; got "
                         f"first={first}, split={split}, t1={t1}, n_log={n_log}, dt={dt}")
    steps = int(round((t1 - split) / dt))
    return np.concatenate([[0.0], np.geomspace(first, split, n_log), split + (t1 - split) *
                           np.arange(1, steps + 1) / steps])


# --- designs ---------------------------------------------------------------------------------------------

def corollary1_design(alpha=ALPHA, *, base=None):
    """Corollary 1, eq. (14), at ``gamma = GAMMA`` and the given ``alpha`` (> 1); cached.

    Parameters
    ----------
    alpha : float
        Corollary 1's scalar (> 1 for a design; any > 0 where the gain is continued).
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    Design
    """
    return _corollary1_design(float(alpha), _base_key(base))


@lru_cache(maxsize=None)
def _corollary1_design(alpha, key):
    s = _section_v(key)
    return closed_form_gain(s.Bw, s.gamma, alpha)


def corollary1_gain(alpha, *, base=None):
    """``alpha K(1)``: Corollary 1's gain continued to any ``alpha > 0`` (for root finding).

    Eq. (14) is linear in ``alpha``; the design itself needs ``alpha > 1``.

    Parameters
    ----------
    alpha : float
        Corollary 1's scalar (> 1 for a design; any > 0 where the gain is continued).
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    numpy.ndarray, shape (8, 8)
    """
    K = corollary1_design(2.0, base=base).K / 2.0 * float(alpha)
    return K


def theorem1_design(*, base=None):
    """Theorem 1 (LMI (9)), the solver's default objective, at ``gamma = GAMMA``; cached.

    Parameters
    ----------
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    Design
    """
    return _theorem1_design(_base_key(base))


@lru_cache(maxsize=None)
def _theorem1_design(key):
    # an LMI solve (and cvxpy's import) costs about 1 s per process; the pages of one build share it
    # through dqlib.output.cached, keyed by the inputs, dqlib's design code and the solver's version
    s = _section_v(key)
    return output.cached("theorem1-design", (s.Bw.tobytes(), float(s.gamma), _design_code_version()),
                         lambda: lmi_gain(s.Bw, s.gamma))


@lru_cache(maxsize=None)
def _design_code_version():
    import hashlib
    from importlib import metadata
    from pathlib import Path

    versions = []
    for package in ("cvxpy", "clarabel", "scs", "ecos", "osqp", "numpy", "scipy"):
        try:
            versions.append((package, metadata.version(package)))
        except metadata.PackageNotFoundError:
            versions.append((package, None))
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.rglob("*.py")):     # any change to dqlib's code: solve again
        digest.update(path.read_bytes())
    return digest.hexdigest(), tuple(versions)


def _named_M(M, Bw, gamma):
    s_hat = sigma_hat(Bw, gamma)
    if M == "sigma_hat":
        return s_hat * np.eye(8)
    if M == "weighted":                       # more weight on the disturbance direction u = B_w/||B_w||
        u = Bw / np.linalg.norm(Bw)
        return s_hat * (np.eye(8) + 3 * u @ u.T)
    if M == "generic":                        # a seeded random rotation, eigenvalues 0.5 ... 2 sigma_hat
        rng = np.random.default_rng(2013)
        Q, _ = np.linalg.qr(rng.standard_normal((8, 8)))
        return s_hat * (Q * np.geomspace(0.5, 2.0, 8)) @ Q.T
    raise ValueError(f"M must be 'sigma_hat', 'weighted', 'generic' or an (8, 8) matrix, got {M!r}")


def theorem2_design(c_are=None, M="sigma_hat", *, base=None):
    """Theorem 2 (ARE (11)) with ``C_ARE = c_are I`` and ``M``; cached for named ``M``.

    Parameters
    ----------
    c_are : float, optional
        ``C_ARE / I`` (> 1).  Default ``ALPHA**2``: the consistent convention,
        under which ``theorem2_design(M="sigma_hat")`` equals
        ``corollary1_design(ALPHA)`` (Corollary 1's proof solves
        ``sigma P P = alpha^2 I``).  ``c_are = ALPHA`` is the theorem's letter,
        ``C_ARE = alpha I``: Corollary 1 at ``sqrt(ALPHA)``.
    M : {"sigma_hat", "weighted", "generic"} or array_like (8, 8)
        ``sigma_hat I``; ``sigma_hat (I + 3 u u^T)`` with ``u = B_w/||B_w||``;
        a seeded generic SPD matrix with eigenvalues ``0.5 ... 2 sigma_hat``;
        or any SPD matrix (not cached).
    base : array_like (8,), optional
    """
    c = ALPHA**2 if c_are is None else float(c_are)
    if isinstance(M, str):
        return _theorem2_design(c, M, _base_key(base))
    s = section_v(base)
    return are_gain(s.Bw, s.gamma, c, np.asarray(M, dtype=float))


@lru_cache(maxsize=None)
def _theorem2_design(c_are, M, key):
    s = _section_v(key)
    return are_gain(s.Bw, s.gamma, c_are, _named_M(M, s.Bw, s.gamma))


def theorem1_as_theorem2(design=None, *, base=None):
    """Remark 1's equivalence, checked: Theorem 1's solution read as a Theorem 2 design.

    With ``K = P^-1 G`` the proof's ``K' = K P^-1 = P^-1 G P^-1``; Theorem 2's
    ``M = 2 K' - B_w B_w^T / gamma^2`` and ``C_ARE = P M P``.  The equivalence
    needs ``M > 0`` and ``C_ARE > I`` (Theorem 2's proof), not ``C_ARE = alpha I``
    (its statement).

    Parameters
    ----------
    design : Design, optional
        A design with a certificate ``(P, G)``; Theorem 1's if None.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    dict
        ``M_min_eig`` (> 0), ``c_are_eigenvalues`` (sorted; > 1), ``are_residual`` (relative,
        ``P M P - C_ARE`` by construction ~ 0) and ``K_gap`` (relative gap between
        Theorem 2's gain ``(B_w B_w^T/gamma^2 + M) P / 2`` and ``K``).
    """
    d = theorem1_design(base=base) if design is None else design
    s = section_v(base)
    P, G = np.asarray(d.certificate.P, dtype=float), np.asarray(d.certificate.G, dtype=float)
    Pinv = np.linalg.inv(P)
    K_prime = Pinv @ G @ Pinv
    M = 2 * K_prime - s.Bw @ s.Bw.T / s.gamma**2
    M = 0.5 * (M + M.T)
    C = P @ M @ P
    C = 0.5 * (C + C.T)
    K2 = 0.5 * (s.Bw @ s.Bw.T / s.gamma**2 + M) @ P
    K = np.asarray(d.K, dtype=float)
    return {"M_min_eig": float(np.linalg.eigvalsh(M)[0]), "c_are_eigenvalues": np.linalg.eigvalsh(C),
            "K_gap": float(np.abs(K2 - K).max() / np.abs(K).max())}


# --- controllers and runs ------------------------------------------------------------------------------

def _error_model_gain(obj):
    return np.asarray(as_controller(obj).error_model_gain, dtype=float)


def _check_model(model):
    if model not in MODELS:
        raise ValueError(f"model must be one of {MODELS}, got {model!r}")


def _check_injection(injection):
    if injection not in INJECTIONS:
        raise ValueError(f"injection must be one of {INJECTIONS}, got {injection!r}")


def _default_B(injection, robot):
    if injection in ("J+B", "N+Bw"):
        return np.asarray(B)
    if injection in ("twist-base", "twist-tool"):   # the pure part of the paper's B: xi = (i + j + k)(1 + eps)
        xi = np.ones((8, 1))
        xi[[0, 4]] = 0.0
        return xi
    return np.ones((robot.dof, 1))                   # "joint": one rad/s per unit omega on every joint


def run(design_or_controller, *, model="robot", zero_initial_error=False, injection="J+B", base=None,
        t_eval=None, disturbance=True, negate_x_d=False, B=None, q0=None):
    """One Section V run of a design, a controller or a gain.

    Parameters
    ----------
    design_or_controller : Design, controller or array_like (8, 8)
    model : {"robot", "error", "linearised"}
    zero_initial_error : bool
        Start at ``theta_d`` (robot) / ``e = 0`` (error, linearised) instead of ``theta_init``.
    injection : str
        One of :data:`INJECTIONS`.
    base : array_like (8,), optional
    t_eval : array_like, optional
        Output times; :func:`time_grid` by default.
    disturbance : bool
        ``False`` runs with ``omega = 0`` (Definition 1 (1)).
    negate_x_d : bool
        Target ``-x_d``, the same pose on the other sheet of the double cover.
    B : array_like, optional
        Disturbance matrix; the injection's default (see module notes).
    q0 : array_like (n,), optional
        Initial joint angles of a robot run (overrides ``zero_initial_error``).

    Returns
    -------
    Trajectory
    """
    _check_model(model)
    _check_injection(injection)
    s = section_v(base)
    t = time_grid() if t_eval is None else np.asarray(t_eval, dtype=float)
    omega = s.omega if disturbance else CosineDisturbance(0.0, DISTURBANCE_FREQUENCY)
    Bm = _default_B(injection, s.robot) if B is None else np.asarray(B, dtype=float)
    x_d = -np.asarray(s.x_d) if negate_x_d else np.asarray(s.x_d)
    if model == "robot":
        controller = as_controller(design_or_controller)
        if q0 is None:
            q0 = s.q_desired if zero_initial_error else s.q_init
        return simulate_robot_fast(s.robot, controller, np.array(q0), x_d, Bm, omega, t, injection=injection)
    from .simulation import simulate_error_model
    if model == "error":
        if injection != "J+B" and injection != "N+Bw":
            raise ValueError("the error model has B_w = H-(x_d) C8 B for every injection; use model='linearised'")
        K = _error_model_gain(design_or_controller)
        Bw = disturbance_gain(x_d, Bm)
        e0 = None if zero_initial_error else invariant_error(s.x_init, x_d)
    else:
        K, Bw = linearised_arm(design_or_controller, injection=injection, base=base, B=Bm)
        e0 = None if zero_initial_error else invariant_error(s.x_init, x_d)
    return simulate_error_model(K, Bw, omega, t, e0=e0)


def _ratio(trajectory):
    from .metrics import noise_to_error_ratio
    return noise_to_error_ratio(trajectory.t, trajectory.e, trajectory.omega)


def noise_to_error_ratio_of(design_or_controller, *, model="robot", injection="J+B", base=None, B=None):
    """The paper's ratio ``int ||e|| / int |omega|`` over ``[0, T1]`` from zero initial error.

    Parameters
    ----------
    design_or_controller : Design, controller or array_like (8, 8)
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.
    B : array_like, optional
        Disturbance matrix; the injection's default if None.

    Returns
    -------
    float
    """
    return _ratio(run(design_or_controller, model=model, zero_initial_error=True, injection=injection,
                      base=base, B=B))


def corollary1_ratio(alpha=ALPHA, *, model="robot", injection="J+B", base=None):
    """Corollary 1's ratio (zero initial error) with the gain ``alpha K(1)``; cached.

    Parameters
    ----------
    alpha : float
        Corollary 1's scalar (> 1 for a design; any > 0 where the gain is continued).
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    float
    """
    return _corollary1_ratio(float(alpha), model, injection, _base_key(base))


@lru_cache(maxsize=None)
def _corollary1_ratio(alpha, model, injection, key):
    base = None if key is None else np.array(key)
    return noise_to_error_ratio_of(corollary1_gain(alpha, base=base), model=model, injection=injection, base=base)


def baseline_ratio(k, *, model="robot", injection="J+B", base=None):
    """The ratio of the baseline [11] with gain ``k`` (zero initial error, on ``vec e``); cached.

    Parameters
    ----------
    k : float
        The baseline's scalar gain, > 0.
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    float
    """
    return _baseline_ratio(float(k), model, injection, _base_key(base))


@lru_cache(maxsize=None)
def _baseline_ratio(k, model, injection, key):
    from .controllers import BaselineController
    base = None if key is None else np.array(key)
    return noise_to_error_ratio_of(BaselineController(k), model=model, injection=injection, base=base)


def corollary1_run(alpha=ALPHA, *, zero_initial_error=False, injection="J+B", base=None, disturbance=True,
                   negate_x_d=False):
    """The Corollary 1 run of Figs. 1-4 (robot model, :func:`transient_time_grid`); cached.

    Parameters
    ----------
    alpha : float
        Corollary 1's scalar (> 1 for a design; any > 0 where the gain is continued).
    zero_initial_error : bool
        Start at ``theta_d`` (zero error) instead of ``theta_init``.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.
    disturbance : bool
        ``False`` runs with ``omega = 0``.
    negate_x_d : bool
        Target ``-x_d`` (the same pose, the other sheet of the double cover).

    Returns
    -------
    Trajectory
    """
    return _corollary1_run(float(alpha), bool(zero_initial_error), injection, _base_key(base), bool(disturbance),
                           bool(negate_x_d))


@lru_cache(maxsize=None)
def _corollary1_run(alpha, zero, injection, key, disturbance, negate):
    base = None if key is None else np.array(key)
    design = corollary1_design(alpha, base=base)
    return run(design, model="robot", zero_initial_error=zero, injection=injection, base=base,
               t_eval=transient_time_grid(), disturbance=disturbance, negate_x_d=negate)


def baseline_run(k, *, zero_initial_error=False, injection="J+B", base=None, disturbance=True):
    """The baseline [11] with gain ``k`` on the robot, :func:`transient_time_grid`; cached.

    Parameters
    ----------
    k : float
        The baseline's scalar gain, > 0.
    zero_initial_error : bool
        Start at ``theta_d`` (zero error) instead of ``theta_init``.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.
    disturbance : bool
        ``False`` runs with ``omega = 0``.

    Returns
    -------
    Trajectory
    """
    return _baseline_run(float(k), bool(zero_initial_error), injection, _base_key(base), bool(disturbance))


@lru_cache(maxsize=None)
def _baseline_run(k, zero, injection, key, disturbance):
    from .controllers import BaselineController
    base = None if key is None else np.array(key)
    return run(BaselineController(k), model="robot", zero_initial_error=zero, injection=injection, base=base,
               t_eval=transient_time_grid(), disturbance=disturbance)


# --- roots --------------------------------------------------------------------------------------------

def _inverse_root(ratio_of, target, x0, *, rtol=1e-7, max_iter=12):
    """Solve ``ratio_of(x) = target`` for a ratio close to ``c / x`` (x = alpha or k).

    Fixed-point steps ``x <- x ratio(x) / target`` (Newton's step for an exact
    ``c/x``), then a bracketed Brent solve if they do not settle.
    """
    from scipy.optimize import brentq

    x = float(x0)
    for _ in range(max_iter):
        r = ratio_of(x)
        if abs(r / target - 1) < rtol:
            return x
        x = x * r / target
    lo, hi = 0.8 * x, 1.25 * x
    return float(brentq(lambda v: ratio_of(v) - target, lo, hi, xtol=rtol * x, rtol=rtol))


def alpha_for_ratio(target=PAPER_RATIO, *, model="robot", injection="J+B", base=None):
    """The ``alpha`` at which Corollary 1's ratio (zero initial error, ``T1``) equals ``target``; cached.

    A root below 1 is returned as is: no admissible ``alpha`` (> 1) gives a
    ratio as large as ``target``.

    Parameters
    ----------
    target : float
        The ratio to reach.
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    float
    """
    _check_model(model)
    _check_injection(injection)
    return _alpha_for_ratio(float(target), model, injection, _base_key(base))


@lru_cache(maxsize=None)
def _alpha_for_ratio(target, model, injection, key):
    base = None if key is None else np.array(key)
    guess = ratio_constant(model="linearised" if model == "robot" else model, injection=injection,
                           base=base) / target
    return _inverse_root(lambda a: corollary1_ratio(a, model=model, injection=injection, base=base),
                         target, guess, rtol=1e-7 if model == "robot" else 1e-10)


def gamma_violation_alpha(*, model="robot", injection="J+B", base=None):
    """The ``alpha`` below which Corollary 1's achieved ratio exceeds ``GAMMA`` (:func:`alpha_for_ratio` at ``GAMMA``).

    Parameters
    ----------
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    float
    """
    return alpha_for_ratio(GAMMA, model=model, injection=injection, base=base)


def matched_baseline_gain(*, target=None, model="robot", injection="J+B", base=None):
    """The baseline gain ``k`` whose ratio equals ``target``; cached.

    ``target`` defaults to Corollary 1's ratio at ``ALPHA`` in the same model
    (Fig. 4's "same control performance").  The ratio is measured on the
    invariant error ``vec e``, from zero initial error.

    Parameters
    ----------
    target : float
        The ratio to reach.
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    float
    """
    _check_model(model)
    _check_injection(injection)
    if target is None:
        target = corollary1_ratio(ALPHA, model=model, injection=injection, base=base)
    return _matched_baseline_gain(float(target), model, injection, _base_key(base))


@lru_cache(maxsize=None)
def _matched_baseline_gain(target, model, injection, key):
    base = None if key is None else np.array(key)
    s = _section_v(key)
    if model == "error":
        guess = np.linalg.norm(s.Bw) / target
    else:
        guess = np.linalg.norm(linearised_arm(np.eye(8), injection=injection, base=base)[1]) / target
    return _inverse_root(lambda k: baseline_ratio(k, model=model, injection=injection, base=base), target,
                         guess, rtol=1e-7 if model == "robot" else 1e-10)


def scale_to_ratio(gain, target, *, model="robot", injection="J+B", base=None):
    """The factor ``s`` with ``ratio(s K) = target`` for an (8, 8) gain or a design (equal achieved attenuation).

    Not cached (the gain is an array).  The ratio of ``s K`` is close to
    ``ratio(K) / s``; solved like :func:`alpha_for_ratio`.

    Parameters
    ----------
    gain : array_like (8, 8) or Design
        The gain to scale.
    target : float
        The ratio to reach.
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.

    Returns
    -------
    float
    """
    _check_model(model)
    K = np.asarray(getattr(gain, "K", gain), dtype=float)
    first = noise_to_error_ratio_of(K, model=model, injection=injection, base=base)
    return _inverse_root(lambda v: noise_to_error_ratio_of(v * K, model=model, injection=injection, base=base),
                         float(target), first / float(target), rtol=1e-7 if model == "robot" else 1e-10)


# --- the linearised arm ----------------------------------------------------------------------------------

def injection_matrix(robot, q, x_d, B, injection="J+B"):
    """The joint velocity ``W`` (``theta'_w = W omega``) a disturbance injects at configuration ``q``.

    ``J^+ B``, ``N^+ B_w``, ``J^+ (H-(x) xi / 2)``, ``J^+ (H+(x) xi / 2)`` or ``B`` for the five
    injections (``vec(xi x) = H-(x) vec xi``, ``vec(x xi) = H+(x) vec xi``, ``x = fkm(q)``).

    Parameters
    ----------
    robot : SerialManipulator
    q : array_like, shape (n,)
    x_d : array_like, shape (8,)
        Desired pose (enters ``B_w = H-(x_d) C8 B`` for ``"N+Bw"``).
    B : array_like
        ``(8, m)`` (or ``(8,)``) for every injection but ``"joint"``, ``(n, m)`` for ``"joint"``; for the
        twist injections its columns must be pure (entries 0 and 4 zero).
    injection : str
        One of :data:`INJECTIONS`.

    Returns
    -------
    numpy.ndarray, shape (n, m)
    """
    _check_injection(injection)
    if injection == "joint":
        return as_disturbance_matrix(B, rows=robot.dof)
    x, J = robot.fkm_and_jacobian(np.asarray(q, dtype=float))
    Jp = np.linalg.pinv(J)
    B = as_disturbance_matrix(B)
    if injection == "J+B":
        return Jp @ B
    if injection == "N+Bw":
        return np.linalg.pinv(error_jacobian(x_d, J)) @ disturbance_gain(x_d, B)
    if np.any(np.abs(B[[0, 4]]) > 0):
        raise ValueError("for a twist injection the columns of B must be pure dual quaternions (entries 0, 4 zero)")
    if injection == "twist-base":
        return Jp @ (0.5 * algebra._haminus8(x) @ B)
    return Jp @ (0.5 * algebra._hamiplus8(x) @ B)


def disturbance_map(injection="J+B", *, base=None, B=None):
    """``D`` with ``theta'_w = D omega`` at ``theta_d`` (the arm at rest at the target).

    :func:`injection_matrix` at the Section V target (``x_d = fkm(theta_d)``).

    Parameters
    ----------
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.
    B : array_like, optional
        Disturbance matrix; the injection's default if None.

    Returns
    -------
    numpy.ndarray, shape (n, m)
    """
    _check_injection(injection)
    s = section_v(base)
    Bm = _default_B(injection, s.robot) if B is None else B
    return injection_matrix(s.robot, s.q_desired, s.x_d, Bm, injection)


def linearised_arm(design_or_controller, *, injection="J+B", base=None, B=None):
    """The arm linearised at ``theta_d`` in the invariant error coordinates.

    With ``theta = theta_d + delta`` the law ``theta' = (T J)^+ K T (x_d - x_m)``
    gives ``delta' = -(T J)^+ K T J delta + D omega`` and ``e = -N delta``, so

    .. math::  \\dot e = -A e - B_{\\text{eff}}\\,\\omega,\\quad
               A = N (T J)^+ K T J N^+ + (I - N N^+),\\quad B_{\\text{eff}} = N D

    (``A = Pi K Pi + I - Pi`` for the H-infinity law, ``Pi = N N^+``; the
    identity on the two directions outside ``range(N)``, which ``B_eff`` never
    excites, keeps ``A`` invertible).

    Parameters
    ----------
    design_or_controller : Design, controller or array_like (8, 8)
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.
    B : array_like, optional
        Disturbance matrix; the injection's default if None.

    Returns
    -------
    A : numpy.ndarray (8, 8)
    Bw_eff : numpy.ndarray (8, m)
    """
    s = section_v(base)
    c = as_controller(design_or_controller)
    J = s.robot.pose_jacobian(np.array(s.q_desired))
    N = error_jacobian(s.x_d, J)
    Np = np.linalg.pinv(N)
    T, K = c.law_matrices(np.array(s.x_d))
    A = N @ np.linalg.pinv(T @ J) @ K @ T @ J @ Np + (np.eye(8) - N @ Np)
    return A, N @ disturbance_map(injection, base=base, B=B)


def ratio_constant(*, model="linearised", injection="J+B", base=None, alpha=ALPHA):
    """``c = alpha * ratio(alpha)``, the constant of ``ratio ~ c / alpha`` for Corollary 1.

    Parameters
    ----------
    model : {"robot", "error", "linearised"}
        The model the number holds in.
    injection : str
        How the disturbance reaches the arm, one of :data:`INJECTIONS`.
    base : array_like, shape (8,), optional
        Unit dual quaternion of a moved base frame (see the module notes); the printed frame if None.
    alpha : float
        Corollary 1's scalar (> 1 for a design; any > 0 where the gain is continued).

    Returns
    -------
    float
    """
    return float(alpha) * corollary1_ratio(alpha, model=model, injection=injection, base=base)


# --- effort, invariance, certificates -------------------------------------------------------------------

def effort_measures(t, theta_dot):
    """``peak = max ||theta'||``, ``integral = int ||theta'|| dt``, ``energy = int ||theta'||^2 dt`` (trapezoid).

    Parameters
    ----------
    t : array_like, shape (T,)
        Times, strictly increasing.
    theta_dot : array_like, shape (T, n)
        Joint velocities.

    Returns
    -------
    dict
    """
    t = np.asarray(t, dtype=float)
    speed = np.linalg.norm(np.asarray(theta_dot, dtype=float), axis=1)
    trap = lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))
    return {"peak": float(speed.max()), "integral": trap(speed), "energy": trap(speed**2)}


def invariance_check(n=500, seed=2013, translation_scale=0.5):
    """Section IV-A: ``max |e(y x_m, y x_d) - e(x_m, x_d)|`` over ``n`` seeded random poses and frames ``y``.

    Also returns the same for the plain ``R^8`` difference of [11], which is not invariant.

    Parameters
    ----------
    n : int
        Number of random cases.
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    translation_scale : float
        Standard deviation of each translation coordinate [m].

    Returns
    -------
    dict
        ``invariant`` (round-off), ``r8_difference`` (order one), ``n``.
    """
    rng = np.random.default_rng(seed)
    x_m = algebra.random_unit(rng, size=n, translation_scale=translation_scale)
    x_d = algebra.random_unit(rng, size=n, translation_scale=translation_scale)
    y = algebra.random_unit(rng, size=n, translation_scale=translation_scale)
    e = invariant_error(x_m, x_d)
    e_moved = invariant_error(algebra.mul(y, x_m), algebra.mul(y, x_d))
    r8 = np.linalg.norm(x_d - x_m, axis=1)
    r8_moved = np.linalg.norm(algebra.mul(y, x_d) - algebra.mul(y, x_m), axis=1)
    return {"invariant": float(np.abs(e_moved - e).max()), "r8_difference": float(np.abs(r8_moved - r8).max()),
            "n": int(n)}


def trivial_lmi_certificate(gamma, Bw=None):
    """A feasible point of LMI (9) for any ``gamma > 0``: ``P = I``, ``G = g I``.

    The Schur complement of (9) at ``P = I`` is
    ``I - 2 G + B_w B_w^T / gamma^2 < 0``, which ``g = 1 + ||B_w||^2/gamma^2``
    satisfies with a wide margin: feasibility of (9) carries no information
    about ``gamma``.

    Parameters
    ----------
    gamma : float
        Attenuation level, > 0.
    Bw : array_like, shape (8, m)
        Disturbance matrix of the error dynamics (Section V's if None).

    Returns
    -------
    P, G : numpy.ndarray, shape (8, 8)
    """
    Bw = section_v().Bw if Bw is None else np.asarray(Bw, dtype=float)
    g = 1.0 + np.linalg.norm(Bw, 2) ** 2 / gamma**2
    return np.eye(8), g * np.eye(8)


def scaled_lmi_max_eig(P, G, Bw, gamma):
    """Largest eigenvalue of LMI (9) after the congruence ``diag(s I, I/gamma)``, ``s = ||G||^-1/2``.

    Congruence keeps the sign of every eigenvalue, and after it both diagonal
    blocks are of order one, so round-off cannot flip the verdict however
    small ``gamma`` is.  Negative: the point is feasible.

    Parameters
    ----------
    P : array_like, shape (8, 8)
    G : array_like, shape (8, 8)
    Bw : array_like, shape (8, m)
        Disturbance matrix of the error dynamics (Section V's if None).
    gamma : float
        Attenuation level, > 0.

    Returns
    -------
    float
    """
    Bw = np.asarray(Bw, dtype=float)
    m = Bw.shape[1]
    s = 1.0 / np.sqrt(max(1.0, np.linalg.norm(G, 2)))
    L = np.block([[s**2 * (np.eye(8) - 2 * G), -s * P @ Bw / gamma], [-s * (P @ Bw).T / gamma, -np.eye(m)]])
    return float(np.linalg.eigvalsh(0.5 * (L + L.T))[-1])


# --- the former entry points ----------------------------------------------------------------------------

def run_error_model(controller, *, zero_initial_error=True, t1=T1, dt=DT, setup=None):
    """Section V in the error model (kept for the tests and the benchmarks; prefer :func:`run`).

    Parameters
    ----------
    controller : Design, controller or array_like (8, 8)
    zero_initial_error : bool
        Start at ``theta_d`` (zero error) instead of ``theta_init``.
    t1 : float
        End time, seconds.
    dt : float
        Output step, seconds.
    setup : SectionV, optional
        The setup; :func:`section_v` if None.

    Returns
    -------
    Trajectory
    """
    return run(controller, model="error", zero_initial_error=zero_initial_error, t_eval=time_grid(t1, dt))


def run_robot_model(controller, *, zero_initial_error=False, t1=T1, dt=DT, setup=None, **kwargs):
    """Section V in the robot model with the *reference* simulator (kept for the tests and the benchmarks).

    Extra keyword arguments go to :func:`dqlib.simulation.simulate_robot` (``method``, ``rtol``, ...);
    prefer :func:`run`, which takes the compiled path (:func:`dqlib.closedloop.simulate_robot_fast`).

    Parameters
    ----------
    controller : Design, controller or array_like (8, 8)
    zero_initial_error : bool
        Start at ``theta_d`` (zero error) instead of ``theta_init``.
    t1 : float
        End time, seconds.
    dt : float
        Output step, seconds.
    setup : SectionV, optional
        The setup; :func:`section_v` if None.

    Returns
    -------
    Trajectory
    """
    from .simulation import simulate_robot

    s = section_v() if setup is None else setup
    q0 = s.q_desired if zero_initial_error else s.q_init
    return simulate_robot(s.robot, as_controller(controller), np.array(q0), np.array(s.x_d), np.asarray(s.B),
                          s.omega, time_grid(t1, dt), **kwargs)
