"""Compiled closed loops of the robot model: one run, batches of runs, and sampled-data loops.

The robot model of :func:`dqlib.simulation.simulate_robot` (the arm in the
loop, ``q' = controller(x_m, J, x_d) + theta'_w``) with the whole right-hand
side -- the chain's pose and Jacobian, the error, the law, the disturbance --
and the integrator compiled with numba (:mod:`dqlib._loop_kernels`): no Python
runs per step.

- :func:`simulate_robot_fast`: one continuous-time run, same arguments and
  result as :func:`~dqlib.simulation.simulate_robot`; Rodas4P2 (a stiffly
  accurate, L-stable Rosenbrock method of order 4, Hairer & Wanner; Steinebach)
  with the Jacobian of the full right-hand side in closed form, or
  ``method="BDF"``, scipy's variable-order BDF compiled (:mod:`dqlib._bdf_kernel`).
- :func:`simulate_robot_batch`: many continuous-time runs in one call, in
  parallel threads (numba ``prange``; each run is computed by the same code
  whatever the number of threads, so the results do not depend on it).
- :func:`simulate_sampled`, :func:`simulate_sampled_batch`: the law run at a
  period ``h`` with a delay of ``d`` periods, per-joint speed limits, encoder
  noise and a controller model that may differ from the true arm.

The disturbance must be a cosine ``omega(t) = a cos(w t)`` (an object with
``amplitude`` and ``frequency``, e.g. :class:`dqlib.experiment.CosineDisturbance`)
or ``None`` (no disturbance).  Its injection into the arm (``injection=``):

``"J+B"``        ``theta'_w = J^+ B omega`` (``B`` (8, m); the default, as ``simulate_robot``)
``"N+Bw"``       ``theta'_w = N^+ B_w omega``, ``N = H-(x_d) C8 J``, ``B_w = H-(x_d) C8 B``
``"twist-base"`` ``theta'_w = J^+ vec(0.5 xi x_m)``, ``xi = B omega`` a pure dual quaternion
                 (a twist in the base frame: ``x_m' = 0.5 xi x_m``)
``"twist-tool"`` ``theta'_w = J^+ vec(0.5 x_m xi)`` (a body twist: ``x_m' = 0.5 x_m xi``)
``"joint"``      ``theta'_w = B omega`` with ``B`` (n, m): a joint-velocity disturbance

Using both cores
----------------
``threads=None`` uses numba's current thread count (``numba.get_num_threads()``),
which is at most the ``NUMBA_NUM_THREADS`` the process started with; the
companion's Makefile and ``conftest.py`` set ``NUMBA_NUM_THREADS=2``, so a
batch uses both cores of a 2-core machine.  Each run is integrated whole by
one thread, so the results do not depend on the thread count (a test compares
1 and 2 threads bit for bit); ``threads`` above the start-up limit is capped
at it (``info["threads"]`` says what was used).  A single run on two or more
threads computes its outputs on a second (Python) thread while the integration
goes on (:func:`_pipelined_run`); the integration itself is sequential.
"""

from dataclasses import dataclass, field
import math
import numbers
import os
import time

import numpy as np

from . import _bdf_kernel as _bdf, _loop_kernels as _lk
from ._validation import (as_array, as_delay, as_noise_sizes, as_positive_scalar, as_speed_limits,
                          as_unit_dual_quaternion)
from .controllers import KinematicController, as_controller, hinf_T
from .simulation import Trajectory, check_singular_start

__all__ = ["BatchTrajectory", "INJECTIONS", "FAST_RTOL", "FAST_ATOL", "simulate_robot_fast",
           "simulate_robot_batch", "simulate_sampled", "simulate_sampled_batch"]

#: The disturbance injections (see the module docstring) and their kernel codes.
INJECTIONS = {"J+B": 0, "N+Bw": 1, "twist-base": 2, "twist-tool": 3, "joint": 4}

#: Default tolerances of the compiled path (joint angles in radians).  Tighter than
#: simulate_robot's (1e-8, 1e-10) because Rodas4's steps are cheap: with these the
#: Section V run agrees with Radau at rtol 1e-13 to about 1e-10 rad (the tests check 1e-9).
FAST_RTOL = 1e-8
FAST_ATOL = 1e-10
_STORE = ("x", "e", "theta_dot", "theta_dot_disturbance")


@dataclass(frozen=True, eq=False)
class BatchTrajectory:
    """Many simulated runs, stacked on a leading run axis ``N``.

    Arrays not asked for with ``store=`` are None.

    Parameters
    ----------
    t : numpy.ndarray, shape (T,)
        Times.
    q : numpy.ndarray, shape (N, T, n)
        Joint angles.
    x : numpy.ndarray, shape (N, T, 8)
        True poses.
    e : numpy.ndarray, shape (N, T, 8)
        Invariant error of the true pose.
    theta_dot : numpy.ndarray, shape (N, T, n)
        The commanded joint velocity (for sampled loops: the one applied over the period).
    omega : numpy.ndarray, shape (N, T, m)
        The disturbance.
    model : str
        ``"robot"`` or ``"robot-sampled"``.
    info : dict
        Solver, tolerances, per-run statistics, ``theta_dot_disturbance`` (N, T, n), threads, wall time.
    """

    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    e: np.ndarray
    theta_dot: np.ndarray
    omega: np.ndarray
    model: str = "robot"
    info: dict = field(default_factory=dict)

    def __len__(self):
        return self.q.shape[0]

    def run(self, i):
        """Run ``i`` as a :class:`~dqlib.simulation.Trajectory`.

        Parameters
        ----------
        i : int
            Index of the run.
        """
        pick = (lambda a: None if a is None else a[i])
        info = {k: v for k, v in self.info.items() if k != "theta_dot_disturbance"}
        info["theta_dot_disturbance"] = pick(self.info.get("theta_dot_disturbance"))
        return Trajectory(t=self.t, e=pick(self.e), omega=self.omega[i], model=self.model, q=self.q[i],
                          x=pick(self.x), theta_dot=pick(self.theta_dot), info=info)


# --- argument checks and packing ----------------------------------------------------------------------

def _robot_arrays(robot, name):
    for attr in ("_dh", "_model", "_modified", "dof"):
        if not hasattr(robot, attr):
            raise TypeError(f"{name} must be a SerialManipulator, got {type(robot).__name__}")
    return (np.ascontiguousarray(robot._dh, dtype=float), np.ascontiguousarray(robot._model, dtype=float),
            bool(robot._modified))


def _count(N, value, name):
    if N is None or value == N or value == 1:
        return value if N is None else N
    raise ValueError(f"{name} stacks {value} runs, but another argument stacks {N}: give every stacked "
                     "argument the same leading length N (or one value to share)")


def _stack(x, name, tail, N):
    """``x`` of shape ``tail`` (shared) or ``(N,) + tail`` (per run) -> (array, N or None)."""
    arr = as_array(x, name, ndim_min=0)
    if arr.shape == tail:
        return arr, N
    if arr.ndim == len(tail) + 1 and arr.shape[1:] == tail:
        return arr, _count(N, arr.shape[0], name)
    shape = "(" + ", ".join(map(str, tail)) + ("," if len(tail) == 1 else "") + ")"
    raise ValueError(f"{name} must have shape {shape} (shared by every run) or (N,) + {shape} (one per run), "
                     f"got {arr.shape}")


def _broadcast(arr, N, tail):
    # always a fresh, writable, C-contiguous float array: one numba specialisation of the kernels
    return np.array(np.broadcast_to(arr, (N,) + tail), dtype=float, order="C", copy=True)


def _models(robot, model_robot, N, base, name="model_robot"):
    """Per-run packed chains: the true arm (moved to ``base``) and the controller's model."""
    dh_t, model_t, mod_t = _robot_arrays(robot, "robot")
    n = robot.dof
    if model_robot is None:
        models = None
    elif isinstance(model_robot, (list, tuple)):
        models = list(model_robot)
        if len(models) == 0:
            raise ValueError(f"{name} must be a SerialManipulator or a list of N of them, got an empty list")
        N = _count(N, len(models), name)
    else:
        models = [model_robot]
    N = 1 if N is None else N
    dh_t = _broadcast(dh_t, N, dh_t.shape)
    model_t = _broadcast(model_t, N, model_t.shape).copy()
    if base is not None:
        model_t[:, n, 0] = base
    if models is None:
        return dh_t, model_t, mod_t, dh_t, model_t, mod_t, True, N
    packed = [_robot_arrays(m, name) for m in models]
    for m in models:
        if m.dof != n:
            raise ValueError(f"{name} must have the robot's {n} joints, got one with {m.dof}")
    mods = {p[2] for p in packed}
    if len(mods) != 1:
        raise ValueError(f"every {name} must use the same DH convention")
    dh_c = _broadcast(np.stack([p[0] for p in packed]), N, dh_t.shape[1:])
    model_c = _broadcast(np.stack([p[1] for p in packed]), N, model_t.shape[1:]).copy()
    if base is not None:
        model_c[:, n, 0] = base
    return dh_t, model_t, mod_t, dh_c, model_c, mods.pop(), False, N


def _controller_list(controllers, N):
    """One controller, a list of N, or an (N, 8, 8) gain stack -> (list of controllers, N or None)."""
    if isinstance(controllers, (list, tuple)):
        if len(controllers) == 0:
            raise ValueError("controllers must be a controller, a list of N controllers or an (N, 8, 8) gain "
                             "stack, got an empty list")
        out = [as_controller(c) for c in controllers]
        return out, _count(N, len(out), "controllers")
    if isinstance(controllers, np.ndarray) and controllers.ndim == 3:
        if controllers.shape[1:] != (8, 8):
            raise ValueError(f"a gain stack must have shape (N, 8, 8), got {controllers.shape}")
        return [as_controller(K) for K in controllers], _count(N, controllers.shape[0], "controllers")
    return [as_controller(controllers)], N


def _omegas(omega, N):
    """None, one cosine or a list of N cosines -> (amplitudes (N?, m), frequencies)."""
    def one(w):
        if w is None:
            return None, 0.0
        if not (hasattr(w, "amplitude") and hasattr(w, "frequency")):
            raise TypeError("omega must be a cosine with `amplitude` and `frequency` attributes (e.g. "
                            "dqlib.experiment.CosineDisturbance) or None; for any other disturbance use "
                            "dqlib.simulation.simulate_robot")
        a = np.atleast_1d(as_array(w.amplitude, "omega.amplitude", ndim_min=0))
        f = float(as_array(w.frequency, "omega.frequency", ndim_min=0))
        if a.ndim != 1:
            raise ValueError(f"omega.amplitude must be a scalar or an (m,) vector, got shape {a.shape}")
        return a, f
    if isinstance(omega, (list, tuple)):
        if len(omega) == 0:
            raise ValueError("omega must be a cosine, None or a list of N of them, got an empty list")
        pairs = [one(w) for w in omega]
        return pairs, _count(N, len(pairs), "omega")
    return [one(omega)], N


def _prepare(robot, controllers, q0, x_d, B, omega, *, base, injection, model_robot):
    """Validate and stack every per-run argument; returns a dict of C-contiguous arrays."""
    if injection not in INJECTIONS:
        raise ValueError(f"injection must be one of {sorted(INJECTIONS)}, got {injection!r}")
    mode = INJECTIONS[injection]
    _robot_arrays(robot, "robot")
    n = robot.dof
    N = None
    q0, N = _stack(q0, "q0", (n,), N)
    x_d, N = _stack(x_d, "x_d", (8,), N)
    as_unit_dual_quaternion(x_d, "x_d")
    if base is not None:
        base, N = _stack(base, "base", (8,), N)
        as_unit_dual_quaternion(base, "base")
    ctrls, N = _controller_list(controllers, N)
    pairs, N = _omegas(omega, N)
    dh_t, model_t, mod_t, dh_c, model_c, mod_c, same, N = _models(robot, model_robot, N, base)
    q0 = _broadcast(q0, N, (n,))
    x_d = _broadcast(x_d, N, (8,))
    rows = n if mode == 4 else 8
    B = as_array(B, "B")
    if B.ndim == 1:
        B = B[:, None]
    if B.ndim != 2 or B.shape[0] != rows:
        raise ValueError(f"B must have shape ({rows},) or ({rows}, m) for injection={injection!r}, got {B.shape}")
    if mode in (2, 3) and np.any(B[[0, 4]] != 0):
        raise ValueError(f"for injection={injection!r} the columns of B must be pure dual quaternions "
                         "(entries 0 and 4 zero): they are twists")
    m = B.shape[1]
    amp = np.zeros((N, m))
    freq = np.zeros(N)
    pairs = pairs * N if len(pairs) == 1 else pairs
    for r, (a, f) in enumerate(pairs):
        if a is None:
            continue
        if a.shape not in ((1,), (m,)):
            raise ValueError(f"omega.amplitude must be a scalar or have B's {m} columns, got shape {a.shape}")
        amp[r] = a
        freq[r] = f
    bvec = np.zeros((N, max(8, n)))
    bvec[:, :rows] = amp @ B.T
    ctrls = ctrls * N if len(ctrls) == 1 else ctrls
    T = np.empty((N, 8, 8))
    K = np.empty((N, 8, 8))
    Tinv = np.empty((N, 8, 8))
    for r in range(N):
        T[r], K[r] = ctrls[r].law_matrices(x_d[r])
        Tinv[r] = hinf_T(x_d[r])
    KT = np.array(K @ T, order="C", copy=True)
    return dict(N=N, n=n, m=m, q0=q0, x_d=x_d, dh_t=dh_t, model_t=model_t, mod_t=mod_t, dh_c=dh_c,
                model_c=model_c, mod_c=mod_c, same=same, T=T, KT=KT, K=K, Tinv=Tinv, mode=mode, bvec=bvec,
                freq=freq, amp=amp, controllers=ctrls)


def _params(P, r):
    return (P["dh_t"][r], P["model_t"][r], P["mod_t"], P["dh_c"][r], P["model_c"][r], P["mod_c"], P["same"],
            P["x_d"][r], P["T"][r], P["KT"][r], P["K"][r], P["Tinv"][r], P["mode"], P["bvec"][r], P["freq"][r])


def _tolerances(rtol, atol, max_step, max_steps):
    for value, name in ((rtol, "rtol"), (atol, "atol")):
        if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if not (isinstance(max_step, numbers.Real) and max_step > 0):
        raise ValueError(f"max_step must be > 0, got {max_step!r}")
    if not (isinstance(max_steps, numbers.Integral) and max_steps > 0):
        raise ValueError(f"max_steps must be a positive integer, got {max_steps!r}")


def _check_times(t_eval):
    t = as_array(t_eval, "t_eval")
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
        raise ValueError("t_eval must be a strictly increasing 1-D array with at least 2 times")
    return np.array(t, dtype=float, order="C", copy=True)


def _store_flags(store):
    store = tuple(store)
    unknown = set(store) - set(_STORE)
    if unknown:
        raise ValueError(f"store must name some of {_STORE}, got {sorted(unknown)}")
    return np.array([s in store for s in _STORE])


def _index(flags, N):
    """Row of each run in the output arrays (0 for a placeholder array that is not stored)."""
    return np.ascontiguousarray(np.arange(N)[None, :] * flags[:, None].astype(np.int64))


def _out_arrays(N, T, n, flags):
    # np.empty, not np.full: the kernels write every entry of a run that succeeds, and the callers set a
    # failed or diverged run to NaN from where it stopped (filling first would write every page twice)
    shapes = [(8,), (8,), (n,), (n,)]
    return [np.empty((N, T) + s) if f else np.empty((1, 1) + s) for f, s in zip(flags, shapes)]


class _Threads:
    """Set numba's thread count for one call (capped at the start-up NUMBA_NUM_THREADS)."""

    def __init__(self, threads):
        import numba

        self.numba = numba
        limit = numba.config.NUMBA_NUM_THREADS
        if threads is None:
            self.count = numba.get_num_threads()
        else:
            if not (isinstance(threads, numbers.Integral) and threads >= 1):
                raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
            self.count = min(int(threads), limit)

    def __enter__(self):
        self.previous = self.numba.get_num_threads()
        self.numba.set_num_threads(self.count)
        return self

    def __exit__(self, *exc):
        self.numba.set_num_threads(self.previous)


_STATUS = {_lk.MAX_STEPS: "the step limit max_steps was reached",
           _lk.STEP_TOO_SMALL: "the step size fell below 1e-14 t",
           _lk.NOT_FINITE: "the state or the right-hand side became non-finite (NaN or inf)"}


def _integrator_error(runs, stats, rtol, atol, method):
    r = runs[0]
    return ValueError(
        f"the {method} integrator failed in run(s) {[int(i) for i in runs[:10]]}{' ...' if len(runs) > 10 else ''}: "
        f"{_STATUS.get(int(stats[r, 0]), 'unknown status')} at t = {stats[r, 6]:.6g}; try looser tolerances "
        f"(rtol={rtol:g}, atol={atol:g}), a larger max_steps, or check for a singular configuration on the way")


def _omega_series(P, t):
    return P["amp"][:, None, :] * np.cos(P["freq"][:, None, None] * t[None, :, None])


# --- public functions ---------------------------------------------------------------------------------

def simulate_robot_fast(robot, controller, q0, x_d, B, omega, t_eval, *, injection="J+B", model_robot=None,
                        rtol=FAST_RTOL, atol=FAST_ATOL, max_step=np.inf, max_steps=1_000_000, jacobian="exact",
                        method="Rodas4P2", threads=None):
    """Robot model, compiled: same arguments and result as :func:`~dqlib.simulation.simulate_robot`.

    Parameters
    ----------
    robot : SerialManipulator
        The true arm.
    controller : KinematicController, Design or (8, 8) gain
        Read with :func:`~dqlib.controllers.as_controller`.
    q0 : array_like, shape (n,)
    x_d : array_like, shape (8,)
    B : array_like, shape (8,) or (8, m); (n, m) for ``injection="joint"``
    omega : cosine or None
        An object with ``amplitude`` and ``frequency`` (``omega(t) = a cos(w t)``).
    t_eval : array_like, shape (T,)
        Output times (dense output of the integrator); the run starts at ``t_eval[0]``.
    injection : str
        See the module docstring.
    model_robot : SerialManipulator, optional
        The controller's kinematic model when it differs from ``robot`` (DH errors).
    rtol, atol : float
        Tolerances on ``q`` (radians).
    max_step : float
        Largest step of the integrator.
    max_steps : int
        Step limit (accepted and rejected).
    jacobian : {"exact", "fd", "stiff"}
        The Jacobian of the right-hand side the Rosenbrock method needs (exactly, for its
        order): ``"exact"`` (the default) in closed form from the chain's second derivatives
        ``d J_i / d q_j = 0.5 l_min(i,j) J_max(i,j)`` (``l_i`` the joint's line) and the
        derivative of the normal-equations pseudo-inverse, falling back to forward
        differences where a normal matrix is singular (an arm with more than 6 joints);
        ``"fd"``: forward differences (``n`` more right-hand sides per step); ``"stiff"``:
        only ``-(T J)^+ K T J`` (inexact: many more steps).
    method : {"Rodas4P2", "Rodas4", "Rodas4P", "BDF"}
        A Rosenbrock method (:data:`dqlib._loop_kernels.METHODS`) or ``"BDF"``, scipy's
        variable-order BDF compiled (:mod:`dqlib._bdf_kernel`): fewer right-hand sides and
        far fewer Jacobians (two thirds of Rodas4P2's integration time on Section V), but at a
        tenth of Rodas4P2's tolerance still four times its error (the performance page
        measures both).
    threads : int, optional
        With 2 or more, the outputs (the pose, error and velocities at each ``t_eval``,
        each point's arithmetic its own, so the result does not depend on it) are computed on a
        second thread while the integration, which is sequential, goes on
        (:func:`_pipelined_run`).

    Returns
    -------
    Trajectory
        ``model = "robot"``; ``info`` has the integrator's statistics.
    """
    P, t, flags = _single_prepare(robot, controller, q0, x_d, B, omega, t_eval, injection, model_robot)
    _tolerances(rtol, atol, max_step, max_steps)
    jac_mode = _jac_mode(jacobian)
    n, T = P["n"], t.size
    Q = np.empty((T, n))
    X, E, TD, DW = (a[0] for a in _out_arrays(1, T, n, flags))
    p = _params(P, 0)
    th = _Threads(threads)
    start = time.perf_counter()
    st, fallbacks = _pipelined_run(P["q0"][0], t, p, (rtol, atol, _initial_step(t), float(max_step), int(max_steps),
                                                      jac_mode), _method(method, bdf=True), Q, (X, E, TD, DW), flags, th.count)
    wall = time.perf_counter() - start
    if st[0] != _lk.OK:
        raise _integrator_error([0], np.array([st]), rtol, atol, method)
    info = {"method": f"{method} (numba)", "jacobian": jacobian, "rtol": rtol, "atol": atol, "steps": st[1],
            "rejected": st[2], "nfev": st[3], "njev": st[4], "svd_fallbacks": int(st[5] + fallbacks),
            "wall_time": wall,
            "threads": th.count,
            "theta_dot_disturbance": DW, "controller": getattr(P["controllers"][0], "name", None),
            "injection": injection}
    return Trajectory(t=t, e=E, omega=_omega_series(P, t)[0], model="robot", q=Q, x=X, theta_dot=TD, info=info)


#: Pieces of the output grid in a single run on two threads (see :func:`_pipelined_run`).
PIPELINE_SEGMENTS = 16
_WORKER = []          # the output thread of _pipelined_run, started on first use
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_WORKER.clear)   # a forked child has the executor but not its thread


def _pipelined_run(q0, t, p, settings, method, Q, arrays, flags, threads):
    """Integrate one run and compute its outputs; returns (integrator status tuple, output SVD fallbacks).

    With one thread: the integration, then the outputs.  With two or more: the output grid is cut
    into segments (:func:`_segments`); this thread integrates segment after segment
    (:func:`dqlib._loop_kernels.rodas_resume` or :func:`dqlib._bdf_kernel.bdf_resume`, the same
    steps as one call) while a second thread
    computes the outputs of the segments already integrated, and this thread joins in once the
    integration is done.  Both kernels release the GIL.  Each output point's arithmetic is its own
    (the outputs are computed by blocks of ``_lk.LANES`` points, one lane per point, and the pieces
    start on whole blocks), so the result is the same bits with any number of threads.
    """
    T, n = Q.shape
    if method == _BDF:
        state = _bdf.bdf_state(n)
        integrate = lambda k_stop: _bdf.bdf_resume(q0, t, p, *settings, Q, k_stop, state)
    else:
        S = np.zeros(_lk.STATE_HEAD + n)
        integrate = lambda k_stop: _lk.rodas_resume(q0, t, p, *settings, Q, method, k_stop, S)
    flags = tuple(map(bool, flags))
    out = lambda k0, k1: _lk.outputs_range(Q, t, p, *arrays, *flags, k0, k1)
    if threads < 2:
        st = integrate(T)
        return st, (out(0, T) if st[0] == _lk.OK else 0)
    import queue
    from concurrent.futures import ThreadPoolExecutor

    if not _WORKER:
        _WORKER.append(ThreadPoolExecutor(max_workers=1, thread_name_prefix="dqlib-outputs"))
    pieces = queue.SimpleQueue()

    def drain(block):
        used = 0
        while True:
            try:
                piece = pieces.get(block=block)
            except queue.Empty:
                return used
            if piece is None:
                return used
            used += out(*piece)

    helper = _WORKER[0].submit(drain, True)
    st = None
    try:
        for k0, k_half, k1 in _segments(T):
            st = integrate(k1)
            if st[0] != _lk.OK:
                break
            # two halves per segment, so that the last segment is shared by both threads
            pieces.put((k0, k_half))
            if k_half < k1:
                pieces.put((k_half, k1))
        mine = drain(False) if st[0] == _lk.OK else 0
    finally:
        pieces.put(None)
        theirs = helper.result()
    return st, mine + theirs


def _segments(T):
    """The segments ``(k0, k_half, k1)`` of a pipelined run's ``T`` output points, each handed over as two halves.

    ``PIPELINE_SEGMENTS`` equal segments, the first of them cut at 2, 4, 8, ... blocks of the output kernel
    (halves of 1, 2, 4, ... blocks): the run's transient takes about a third of the integration for the first
    twenty points, so small first segments hand the second thread its first points sooner.  Every boundary but
    ``T`` is on a whole block (a partial block costs a whole one); a segment shorter than two blocks is one
    half (``k_half == k1``).
    """
    L = _lk.LANES
    edges = np.round(np.linspace(0, T, PIPELINE_SEGMENTS + 1) / (2 * L)).astype(int) * (2 * L)
    edges = [int(k) for k in edges[1:-1] if 0 < k < T] + [T]
    early, k = [], 2 * L
    while k < edges[0]:
        early.append(k)
        k *= 2
    out, k0 = [], 0
    for k1 in early + edges:
        if k1 > k0:
            half = k0 + (k1 - k0) // (2 * L) * L if k1 - k0 >= 2 * L else k1
            out.append((k0, half, k1))
            k0 = k1
    return out


_BDF = len(_lk.METHODS)


def _method(method, bdf=False):
    """The kernel code of ``method`` (a Rosenbrock tableau, or ``_BDF`` where ``bdf`` allows it)."""
    known = _lk.METHODS + (("BDF",) if bdf else ())
    if method not in known:
        raise ValueError(f"method must be one of {known}, got {method!r}")
    return known.index(method)


_JACOBIANS = {"fd": 0, "stiff": 1, "exact": 2}


def _jac_mode(jacobian):
    if jacobian not in _JACOBIANS:
        raise ValueError(f"jacobian must be one of {sorted(_JACOBIANS)}, got {jacobian!r}")
    return _JACOBIANS[jacobian]


def _initial_step(t):
    return float(min(1e-5, (t[-1] - t[0]) / 10))


def _single_prepare(robot, controller, q0, x_d, B, omega, t_eval, injection, model_robot):
    if isinstance(controller, (list, tuple)) or (isinstance(controller, np.ndarray) and controller.ndim == 3):
        raise TypeError("controller must be one controller; for many runs use simulate_robot_batch")
    _robot_arrays(robot, "robot")
    q0 = as_array(q0, "q0")
    if q0.shape != (robot.dof,):
        raise ValueError(f"q0 must have shape ({robot.dof},), got {q0.shape}")
    x_d = as_unit_dual_quaternion(x_d, "x_d")
    if x_d.shape != (8,):
        raise ValueError(f"x_d must have shape (8,), got {x_d.shape}")
    if isinstance(omega, (list, tuple)):
        raise TypeError("omega must be one cosine or None; for many runs use simulate_robot_batch")
    if model_robot is not None and isinstance(model_robot, (list, tuple)):
        raise TypeError("model_robot must be one SerialManipulator; for many runs use simulate_robot_batch")
    t = _check_times(t_eval)
    P = _prepare(robot, controller, q0, x_d, B, omega, base=None, injection=injection, model_robot=model_robot)
    check_singular_start(model_robot or robot, q0, P["T"][0], name="q0")
    return P, t, _store_flags(_STORE)


def simulate_robot_batch(robot, controllers, q0, x_d, B, omega, t_eval, *, base=None, injection="J+B",
                         threads=None, model_robot=None, rtol=FAST_RTOL, atol=FAST_ATOL, max_step=np.inf,
                         max_steps=1_000_000, jacobian="exact", method="Rodas4P2", store=_STORE, on_failure="raise"):
    """Many robot-model runs in one call (compiled, in parallel threads).

    Every per-run argument may be shared (one value) or stacked on a leading
    axis of length ``N`` (all stacked arguments must agree on ``N``).

    Parameters
    ----------
    robot : SerialManipulator
        The true arm (shared).
    controllers : controller, Design, (8, 8) gain, a list of N of them, or an (N, 8, 8) gain stack
    q0 : array_like, shape (n,) or (N, n)
    x_d : array_like, shape (8,) or (N, 8)
    B : array_like, shape (8, m) (shared); (n, m) for ``injection="joint"``
    omega : cosine, None, or a list of N of them
        Per-run amplitudes and frequencies.
    t_eval : array_like, shape (T,)
        Output times, shared.
    base : array_like, shape (8,) or (N, 8), optional
        The arm's base frame per run (replaces ``robot.base`` for the true arm
        and the controller's model; ``x_d`` stays in the world frame).
    injection : str
        See the module docstring (shared).
    threads : int, optional
        Number of threads (see the module docstring); the results do not depend on it.
    model_robot : SerialManipulator or a list of N, optional
        The controller's kinematic model (e.g. with DH errors); ``robot`` is the true arm.
    rtol, atol, max_step, max_steps, jacobian, method
        As for :func:`simulate_robot_fast`.
    store : tuple of str
        Which of ``"x", "e", "theta_dot", "theta_dot_disturbance"`` to keep (``q`` is always
        kept); memory is ``N T (16 + 2 n) 8`` bytes with all of them.
    on_failure : {"raise", "nan"}
        A failed run raises ``ValueError`` naming it, or is left as NaN and flagged in
        ``info["failed"]`` (``info["t_reached"]`` holds the time each run got to).

    Returns
    -------
    BatchTrajectory
    """
    if on_failure not in ("raise", "nan"):
        raise ValueError(f"on_failure must be 'raise' or 'nan', got {on_failure!r}")
    t = _check_times(t_eval)
    _tolerances(rtol, atol, max_step, max_steps)
    jac_mode = _jac_mode(jacobian)
    flags = _store_flags(store)
    P = _prepare(robot, controllers, q0, x_d, B, omega, base=base, injection=injection, model_robot=model_robot)
    N, n, T = P["N"], P["n"], t.size
    Q = np.empty((N, T, n))
    X, E, TD, DW = _out_arrays(N, T, n, flags)
    stats = np.zeros((N, 7))
    with _Threads(threads) as th:
        start = time.perf_counter()
        _lk.run_batch(P["q0"], t, P["dh_t"], P["model_t"], P["mod_t"], P["dh_c"], P["model_c"], P["mod_c"],
                      P["same"], P["x_d"], P["T"], P["KT"], P["K"], P["Tinv"], P["mode"], P["bvec"], P["freq"],
                      rtol, atol, _initial_step(t), float(max_step), int(max_steps), jac_mode, Q, X, E, TD, DW,
                      flags, _index(flags, N), stats, _method(method))
        wall = time.perf_counter() - start
    failed = np.flatnonzero(stats[:, 0] != _lk.OK)
    if failed.size and on_failure == "raise":
        raise _integrator_error(failed, stats, rtol, atol, method)
    for a in (Q, X, E, TD, DW):
        if a.shape[0] == N:
            a[failed] = np.nan
    info = {"method": f"{method} (numba)", "jacobian": jacobian, "rtol": rtol, "atol": atol, "threads": th.count,
            "steps": stats[:, 1].astype(int), "rejected": stats[:, 2].astype(int), "nfev": stats[:, 3].astype(int),
            "svd_fallbacks": stats[:, 5].astype(int), "failed": failed, "t_reached": stats[:, 6].copy(),
            "wall_time": wall, "injection": injection,
            "theta_dot_disturbance": DW if flags[3] else None}
    keep = (lambda a, f: a if f else None)
    return BatchTrajectory(t=t, q=Q, x=keep(X, flags[0]), e=keep(E, flags[1]), theta_dot=keep(TD, flags[2]),
                           omega=_omega_series(P, t), model="robot", info=info)


# --- sampled-data loops ---------------------------------------------------------------------------------

_HOLDS = {"euler": 0, "zoh": 1}


def _sampled_checks(h, t1, delay, hold, substeps):
    h = as_positive_scalar(h, "h", hint="(seconds)")
    t1 = as_positive_scalar(t1, "t1", hint="(seconds)")
    steps = int(round(t1 / h))
    if steps < 1 or abs(steps * h - t1) > 1e-9 * t1:
        raise ValueError(f"t1 must be a whole number of periods h: t1 / h = {t1 / h!r}")
    as_delay(delay)
    if hold not in _HOLDS:
        raise ValueError(f"hold must be 'euler' or 'zoh', got {hold!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, numbers.Integral) or substeps < 1:
        raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
    return steps


def _limits(limit, N, n):
    if limit is None:
        return np.full((N, n), np.inf)
    return as_speed_limits(limit, n, "joint_speed_limit", runs=N)


def _noise(encoder_noise, seed, N):
    sigma = as_noise_sizes(encoder_noise, "encoder_noise", runs=N)
    if seed is None:
        if np.any(sigma > 0):
            raise ValueError("encoder_noise > 0 needs a seed (an int) so that the run can be repeated")
        seed = 0
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"seed must be a non-negative int, got {seed!r}")
    seeds = np.random.SeedSequence(int(seed)).generate_state(N, dtype=np.uint64)
    return sigma, seeds


def simulate_sampled_batch(robot, controllers, q0, x_d, B, omega, *, h, t1, delay=0, joint_speed_limit=None,
                           hold="euler", model_robot=None, encoder_noise=0.0, seed=None, injection="J+B",
                           base=None, threads=None, substeps=4, store=_STORE):
    """Many sampled-data loops in one call: the law run every ``h`` seconds.

    At ``t_k = k h`` the controller reads ``theta_k + n_k`` (encoder noise
    ``n_k ~ N(0, encoder_noise^2)`` per joint, seeded), computes
    ``u_k = law(fkm_c(theta_k + n_k), J_c)`` with its own kinematic model,
    clips each joint to ``|u| <= joint_speed_limit``, and the arm receives
    ``u_{k-d}`` (``delay`` = d periods; zero before the first command arrives).

    ``hold="euler"``: ``theta_{k+1} = theta_k + h (u_{k-d} + theta'_w(theta_k, t_k))`` (the forward
    Euler update of eq. (2); with ``h = 1`` and no disturbance this is the authors' 2013 C++
    update ``theta <- theta + N^+ K e`` per call, ``t1`` then counting calls).
    ``hold="zoh"``: the command is held over the period and the arm integrates
    ``theta' = u_{k-d} + theta'_w(theta, t)`` (the disturbance acting continuously) with
    ``substeps`` classical Runge--Kutta steps per period.

    Parameters
    ----------
    robot, controllers, q0, x_d, B, omega, base, injection, threads, store
        As for :func:`simulate_robot_batch`.
    h : float
        Sample period (s), > 0.
    t1 : float
        Duration (s), a whole number of periods.
    delay : int
        Delay in periods, >= 0.
    joint_speed_limit : float, (n,) or (N, n), optional
        Per-joint ``|theta'|`` limits (rad/s), > 0; ``inf`` means none.
    hold : {"euler", "zoh"}
    model_robot : SerialManipulator or a list of N, optional
        The controller's kinematic model.
    encoder_noise : float or (N,)
        Standard deviation of the joint-encoder noise (rad), >= 0.
    seed : int, optional
        Needed when ``encoder_noise > 0``; run ``r`` draws from stream ``r`` of
        ``numpy.random.SeedSequence(seed)`` (independent of the thread count).
    substeps : int
        Runge--Kutta steps per period for ``hold="zoh"``.

    Returns
    -------
    BatchTrajectory
        ``model = "robot-sampled"``, ``t = k h``; a run that diverges (non-finite or
        ``|theta| > 1e12``) is NaN from there on and listed in ``info["diverged"]``.
    """
    steps = _sampled_checks(h, t1, delay, hold, substeps)
    flags = _store_flags(store)
    P = _prepare(robot, controllers, q0, x_d, B, omega, base=base, injection=injection, model_robot=model_robot)
    N, n = P["N"], P["n"]
    limit = _limits(joint_speed_limit, N, n)
    sigma, seeds = _noise(encoder_noise, seed, N)
    T = steps + 1
    t = np.arange(T) * float(h)
    Q = np.empty((N, T, n))
    X, E, TD, DW = _out_arrays(N, T, n, flags)
    stats = np.zeros((N, 3))
    with _Threads(threads) as th:
        start = time.perf_counter()
        _lk.sampled_batch(P["q0"], float(h), steps, P["dh_t"], P["model_t"], P["mod_t"], P["dh_c"], P["model_c"],
                          P["mod_c"], P["same"], P["x_d"], P["T"], P["KT"], P["K"], P["Tinv"], P["mode"], P["bvec"],
                          P["freq"], int(delay), limit, _HOLDS[hold], int(substeps), sigma, seeds, Q, X, E, TD, DW,
                          flags, _index(flags, N), stats)
        wall = time.perf_counter() - start
    diverged = np.flatnonzero(stats[:, 0] != _lk.OK)
    for r in diverged:
        k = int(stats[r, 2])
        for a in (Q, X, E, TD, DW):
            if a.shape[0] == N:
                a[r, k:] = np.nan
    info = {"method": f"sampled ({hold})", "h": float(h), "delay": int(delay), "hold": hold, "threads": th.count,
            "substeps": int(substeps) if hold == "zoh" else None, "diverged": diverged,
            "svd_fallbacks": stats[:, 1].astype(int), "wall_time": wall, "injection": injection,
            "theta_dot_disturbance": DW if flags[3] else None, "encoder_noise": sigma, "seed": seed}
    keep = (lambda a, f: a if f else None)
    return BatchTrajectory(t=t, q=Q, x=keep(X, flags[0]), e=keep(E, flags[1]), theta_dot=keep(TD, flags[2]),
                           omega=_omega_series(P, t), model="robot-sampled", info=info)


def simulate_sampled(robot, controller, q0, x_d, B, omega, *, h, t1, delay=0, joint_speed_limit=None,
                     hold="euler", model_robot=None, encoder_noise=0.0, seed=None, injection="J+B", substeps=4):
    """One sampled-data loop (see :func:`simulate_sampled_batch`); returns a :class:`Trajectory`.

    Parameters
    ----------
    robot : SerialManipulator
    controller : KinematicController, Design or (8, 8) gain
    q0 : array_like, shape (n,)
    x_d : array_like, shape (8,)
    B : array_like, shape (8, m); (n, m) for ``injection="joint"``
    omega : cosine or None
    h, t1, delay, joint_speed_limit, hold, model_robot, encoder_noise, seed, injection, substeps
        As for :func:`simulate_sampled_batch` (one run: ``joint_speed_limit`` scalar or (n,)).

    Returns
    -------
    Trajectory
        ``model = "robot-sampled"``; ``info["diverged"]`` is True if the loop blew up.
    """
    if isinstance(controller, (list, tuple)) or (isinstance(controller, np.ndarray) and controller.ndim == 3):
        raise TypeError("controller must be one controller; for many runs use simulate_sampled_batch")
    q = as_array(q0, "q0")
    if q.shape != (getattr(robot, "dof", -1),):
        raise ValueError(f"q0 must have shape ({getattr(robot, 'dof', '?')},), got {q.shape}")
    xd = as_unit_dual_quaternion(x_d, "x_d")
    if xd.shape != (8,):
        raise ValueError(f"x_d must have shape (8,), got {xd.shape}")
    if isinstance(omega, (list, tuple)) or isinstance(model_robot, (list, tuple)):
        raise TypeError("omega and model_robot must be single values; for many runs use simulate_sampled_batch")
    b = simulate_sampled_batch(robot, controller, q, xd, B, omega, h=h, t1=t1, delay=delay,
                               joint_speed_limit=joint_speed_limit, hold=hold, model_robot=model_robot,
                               encoder_noise=encoder_noise, seed=seed, injection=injection, threads=1,
                               substeps=substeps)
    tr = b.run(0)
    tr.info["diverged"] = bool(b.info["diverged"].size)
    tr.info["controller"] = getattr(as_controller(controller), "name", None)
    return tr
