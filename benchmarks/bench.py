"""Speed of dqlib against DQ Robotics' Python binding and pure-Python peers (issue 3).

A script, not a test.  It times, as the median of repeated runs on this machine,

* the dual-quaternion product,
* ``fkm`` of the Comau SMART SiX,
* ``fkm`` + ``pose_jacobian`` of the Comau,

each per call (one pose / one configuration) and batched over 10^4 of them
(reported per item), for

* dqlib (this package; NumPy + numba),
* DQ Robotics' Python binding ``dqrobotics`` (a C++ core; batches are Python loops),
* pytransform3d (the product: NumPy) and roboticstoolbox-python (ETS ``eval`` /
  ``jacob0``, C-backed; its Jacobian is the 6 x n geometric one, the comparable work),

and checks in the same run that all of them agree on the numbers.  With
``--notebooks`` it also times (in the project's own environment, ``.venv``) the
execution of every notebook in ``book/`` in a fresh kernel, the strict book build
and the Section V robot-model run.  The table is printed and written to
``benchmarks/results.json``, which ``book/11_performance.ipynb`` renders.

Usage::

    python -m venv .venv-bench && .venv-bench/bin/pip install -r requirements-bench.txt \\
        && .venv-bench/bin/pip install --no-deps -e .
    .venv-bench/bin/python benchmarks/bench.py [--notebooks] [--quick]

Libraries that are not installed are reported as "not installed" and skipped.
"""

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

import dqlib  # noqa: E402
from dqlib.robots import comau_smart_six  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results.json"
BATCH = 10_000
SEED = 20130506
TARGETS_US = {"fkm+pose_jacobian per call": 20.0, "fkm+pose_jacobian batched": 1.0}
# The Comau as DQ Robotics' MATLAB robots/ComauSmartSixRobot.m (modified DH; dqlib.robots cites it).
PI = np.pi
COMAU_MDH = np.array([
    [0, -PI / 2, PI / 2, 0, 0, 0],
    [-0.45, 0, 0, -0.64707, 0, -0.095],
    [0, 0.150, 0.590, 0.13, 0, 0],
    [PI, PI / 2, PI, -PI / 2, -PI / 2, PI / 2],
    [0, 0, 0, 0, 0, 0],
])


# --- timing ----------------------------------------------------------------------------------------

def median_seconds(fn, *, items=1, repeat=15, min_time=0.02):
    """Median over ``repeat`` runs of the time of one call of ``fn``, divided by ``items``.

    Each run calls ``fn`` ``number`` times, with ``number`` chosen once so that a run
    lasts at least ``min_time`` seconds (timer resolution and call overhead then
    vanish); the median of the runs is robust to the odd slow run on a shared machine.
    """
    fn()                                           # warm up (numba dispatch, caches)
    number = 1
    while True:
        start = time.perf_counter()
        for _ in range(number):
            fn()
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            break
        number *= 2 if elapsed <= 0 else max(2, int(1.5 * min_time / elapsed))
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        runs.append((time.perf_counter() - start) / number)
    return statistics.median(runs) / items


def version(package):
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


# --- the libraries ---------------------------------------------------------------------------------

def dqlib_cases(rng):
    robot = comau_smart_six()
    a, b = dqlib.random_unit(rng, 2)
    A, B = dqlib.random_unit(rng, (2, BATCH))
    q = rng.uniform(-PI, PI, 6)
    Q = rng.uniform(-PI, PI, (BATCH, 6))
    return {
        "product per call": (lambda: dqlib.mul(a, b), 1),
        "product batched": (lambda: dqlib.mul(A, B), BATCH),
        "fkm per call": (lambda: robot.fkm(q), 1),
        "fkm batched": (lambda: robot.fkm(Q), BATCH),
        "fkm+pose_jacobian per call": (lambda: robot.fkm_and_jacobian(q), 1),
        "fkm+pose_jacobian batched": (lambda: robot.fkm_and_jacobian(Q), BATCH),
    }, {"fkm then pose_jacobian per call (two calls)": (lambda: (robot.fkm(q), robot.pose_jacobian(q)), 1)}


def dq_robotics_arm():
    import dqrobotics
    from dqrobotics.robot_modeling import DQ_SerialManipulatorMDH

    # The binding's ComauSmartSixRobot.kinematics() raises "not compatible with this version",
    # so the same modified-DH arm is built from the table, with the effector i*k.
    arm = DQ_SerialManipulatorMDH(COMAU_MDH)
    arm.set_effector(dqrobotics.i_ * dqrobotics.k_)
    return arm


def dq_robotics_cases(rng):
    import dqrobotics

    arm = dq_robotics_arm()
    a, b = (dqrobotics.DQ(v) for v in dqlib.random_unit(rng, 2))
    As = [dqrobotics.DQ(v) for v in dqlib.random_unit(rng, BATCH)]
    Bs = [dqrobotics.DQ(v) for v in dqlib.random_unit(rng, BATCH)]
    q = rng.uniform(-PI, PI, 6)
    Q = rng.uniform(-PI, PI, (BATCH, 6))

    def loop_fkm():
        for qi in Q:
            arm.fkm(qi)

    def loop_both():
        for qi in Q:
            arm.fkm(qi)
            arm.pose_jacobian(qi)

    def loop_product():
        for x, y in zip(As, Bs):
            x * y

    return {
        "product per call": (lambda: a * b, 1),
        "product batched": (loop_product, BATCH),
        "fkm per call": (lambda: arm.fkm(q), 1),
        "fkm batched": (loop_fkm, BATCH),
        "fkm+pose_jacobian per call": (lambda: (arm.fkm(q), arm.pose_jacobian(q)), 1),
        "fkm+pose_jacobian batched": (loop_both, BATCH),
    }, {}


def pytransform3d_cases(rng):
    import pytransform3d.trajectories as ptr
    import pytransform3d.transformations as pt

    a, b = dqlib.random_unit(rng, 2)
    A, B = dqlib.random_unit(rng, (2, BATCH))
    return {
        "product per call": (lambda: pt.concatenate_dual_quaternions(a, b), 1),
        "product batched": (lambda: ptr.batch_concatenate_dual_quaternions(A, B), BATCH),
    }, {}


def rtb_arm():
    import roboticstoolbox as rtb
    from spatialmath import SE3

    links = [rtb.RevoluteMDH(d=d, a=a, alpha=alpha, offset=theta) for theta, d, a, alpha in COMAU_MDH[:4].T]
    return rtb.DHRobot(links, tool=SE3.Ry(PI), name="Comau SMART SiX").ets()


def rtb_cases(rng):
    ets = rtb_arm()
    q = rng.uniform(-PI, PI, 6)
    Q = rng.uniform(-PI, PI, (BATCH, 6))

    def loop_fkm():
        for qi in Q:
            ets.eval(qi)

    def loop_both():
        for qi in Q:
            ets.eval(qi)
            ets.jacob0(qi)

    return {
        "fkm per call": (lambda: ets.eval(q), 1),
        "fkm batched": (loop_fkm, BATCH),
        "fkm+pose_jacobian per call": (lambda: (ets.eval(q), ets.jacob0(q)), 1),
        "fkm+pose_jacobian batched": (loop_both, BATCH),
    }, {}


LIBRARIES = {
    "dqlib": ("dqlib", dqlib_cases),
    "DQ Robotics (dqrobotics)": ("dqrobotics", dq_robotics_cases),
    "pytransform3d": ("pytransform3d", pytransform3d_cases),
    "roboticstoolbox (ETS)": ("roboticstoolbox-python", rtb_cases),
}
ROWS = ["product per call", "product batched", "fkm per call", "fkm batched",
        "fkm+pose_jacobian per call", "fkm+pose_jacobian batched"]


# --- agreement -------------------------------------------------------------------------------------

def _homogeneous(x):
    w, i, j, k = dqlib.rotation(x)
    rot = np.array([[1 - 2 * (j * j + k * k), 2 * (i * j - w * k), 2 * (i * k + w * j)],
                    [2 * (i * j + w * k), 1 - 2 * (i * i + k * k), 2 * (j * k - w * i)],
                    [2 * (i * k - w * j), 2 * (j * k + w * i), 1 - 2 * (i * i + j * j)]])
    return np.block([[rot, dqlib.translation(x)[:, None]], [np.zeros((1, 3)), 1.0]])


def _geometric_jacobian(x, J):
    """[v; w] (6 x n, world frame) from the pose Jacobian: w = vec3(2 P' P*), v = p' = d(2 D P*)."""
    P, D = x[:4], x[4:]
    conj4 = np.array([1.0, -1, -1, -1])
    w = 2 * dqlib.haminus4(P * conj4) @ J[:4]
    v = 2 * (dqlib.haminus4(P * conj4) @ J[4:] + dqlib.hamiplus4(D) @ (conj4[:, None] * J[:4]))
    return np.vstack([v[1:], w[1:]])


def agreement(rng, available):
    """Largest absolute differences between dqlib and each peer at 100 random inputs."""
    robot = comau_smart_six()
    qs = rng.uniform(-PI, PI, (100, 6))
    xs = dqlib.random_unit(rng, (2, 100))
    out = {}
    if "dqrobotics" in available:
        import dqrobotics

        arm = dq_robotics_arm()
        out["DQ Robotics fkm (vec8)"] = max(np.abs(dqrobotics.vec8(arm.fkm(q)) - robot.fkm(q)).max() for q in qs)
        out["DQ Robotics pose_jacobian"] = max(np.abs(arm.pose_jacobian(q) - robot.pose_jacobian(q)).max()
                                               for q in qs)
        out["DQ Robotics product"] = max(np.abs(dqrobotics.vec8(dqrobotics.DQ(a) * dqrobotics.DQ(b))
                                                - dqlib.mul(a, b)).max() for a, b in zip(*xs))
    if "pytransform3d" in available:
        import pytransform3d.trajectories as ptr
        import pytransform3d.transformations as pt

        out["pytransform3d product"] = max(np.abs(pt.concatenate_dual_quaternions(a, b) - dqlib.mul(a, b)).max()
                                           for a, b in zip(*xs))
        out["pytransform3d batched product"] = float(np.abs(ptr.batch_concatenate_dual_quaternions(*xs)
                                                            - dqlib.mul(*xs)).max())
    if "roboticstoolbox-python" in available:
        ets = rtb_arm()
        out["roboticstoolbox fkm (4x4 pose)"] = max(np.abs(ets.eval(q) - _homogeneous(robot.fkm(q))).max()
                                                    for q in qs)
        out["roboticstoolbox jacob0 (geometric)"] = max(
            np.abs(ets.jacob0(q) - _geometric_jacobian(*robot.fkm_and_jacobian(q))).max() for q in qs)
    return {k: float(v) for k, v in out.items()}


# --- the project's own timings (notebooks, book, Section V) -----------------------------------------

def project_timings(python):
    """Run benchmarks/project_times.py in the project's environment and return its JSON."""
    helper = ROOT / "benchmarks" / "project_times.py"
    done = subprocess.run([str(python), str(helper)], cwd=ROOT, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        sys.stderr.write(done.stderr)
        raise SystemExit(f"{helper.name} failed with exit code {done.returncode}")
    return json.loads(done.stdout.strip().splitlines()[-1])


# --- report ----------------------------------------------------------------------------------------

def machine():
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "numpy": np.__version__,
        "numba": version("numba"),
        "dqrobotics": version("dqrobotics"),
        "pytransform3d": version("pytransform3d"),
        "roboticstoolbox-python": version("roboticstoolbox-python"),
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "threads": "OMP/OPENBLAS/MKL/NUMBA_NUM_THREADS=1",
        # other processes share the machine; a load above the CPU count slows every row
        "load_average_1min_at_start": round(os.getloadavg()[0], 2),
    }


def fmt_us(seconds):
    if seconds is None:
        return "-"
    us = seconds * 1e6
    return f"{us:.3g}"


def print_table(results):
    libs = list(results["times_s"])
    width = max(len(r) for r in ROWS + list(results["extra_times_s"])) + 2
    print(f"\n{'microseconds (median)':<{width}}" + "".join(f"{lib:>28}" for lib in libs))
    for row in ROWS:
        print(f"{row:<{width}}" + "".join(f"{fmt_us(results['times_s'][lib].get(row)):>28}" for lib in libs))
    for row, t in results["extra_times_s"].items():
        print(f"{row:<{width}}{fmt_us(t):>28}")
    print("\nbatched rows: per item of a batch of 10^4 (dqlib vectorized; peers in a Python loop unless vectorized)")
    print("\nagreement with dqlib (largest absolute difference):")
    for name, diff in results["agreement_max_abs_diff"].items():
        print(f"  {name:<40} {diff:.2e}")
    for name, value in results.get("project", {}).items():
        print(f"  {name}: {value}")


def closed_loop(repeat, runs=1000, threads=2):
    """Closed-loop rows (issue 13): the 10 s Section V run from x_init, 1 ms output grid, per run.

    today's ``simulate_robot`` (LSODA, Python RHS), ``simulate_robot_fast`` (compiled Rodas4P2 with the
    closed-form Jacobian; its outputs computed on a second thread while the integration goes on, then on one
    thread; the compiled BDF on two threads; Rodas4P2 with the difference-quotient Jacobian of the first version;
    the integrations alone), ``simulate_robot_batch`` per run (``runs`` random initial angles, 10 ms output
    grid, ``threads`` threads), the sampled loop (h = 1 ms, Euler), each the median of ``repeat`` interleaved
    rounds (:func:`interleaved_medians`; the batch: of 3 runs), and the agreement of the paths with Radau at
    rtol 1e-12 in the same run.
    """
    import numba

    from dqlib import HInfController, closed_form_gain
    from dqlib.closedloop import simulate_robot_batch, simulate_robot_fast, simulate_sampled
    from dqlib.experiment import ALPHA, section_v, time_grid
    from dqlib.simulation import simulate_robot

    s = section_v()
    c = HInfController(closed_form_gain(s.Bw, s.gamma, ALPHA))
    t = time_grid(10.0, 1e-3)
    args = (s.robot, c, s.q_init, s.x_d, s.B, s.omega, t)
    threads = min(threads, numba.config.NUMBA_NUM_THREADS)

    def med(fn, k):
        return interleaved_medians({"one": fn}, k)["one"]

    fast = lambda **kw: simulate_robot_fast(*args, **kw)
    bdf = dict(method="BDF", rtol=BDF_RTOL, atol=BDF_RTOL / 100)
    rows = interleaved_medians(
        {"simulate_robot (LSODA, today)": lambda: simulate_robot(*args),
         "simulate_robot_fast (Rodas4P2, numba; outputs on a second thread during the integration)":
             lambda: fast(threads=threads),
         "simulate_robot_fast, 1 thread": lambda: fast(threads=1),
         f"simulate_robot_fast, method='BDF' (rtol {BDF_RTOL:g}), 2 threads": lambda: fast(threads=threads, **bdf),
         "simulate_robot_fast, 1 thread, difference-quotient Jacobian": lambda: fast(threads=1, jacobian="fd"),
         "of which the integration alone (Rodas4P2, no outputs, 1 thread)":
             lambda: simulate_robot_batch(*args, threads=1, store=()),
         f"the integration alone, BDF (rtol {BDF_RTOL:g})": lambda: bdf_integration(s, c, t, BDF_RTOL),
         "simulate_sampled (h = 1 ms, Euler)":
             lambda: simulate_sampled(s.robot, c, s.q_init, s.x_d, s.B, s.omega, h=1e-3, t1=10.0)}, repeat)
    rng = np.random.default_rng(SEED)
    q0 = s.q_desired + rng.uniform(-0.3, 0.3, (runs, 6))
    tb = time_grid(10.0, 1e-2)
    batch = lambda: simulate_robot_batch(s.robot, c, q0, s.x_d, s.B, s.omega, tb, threads=threads,
                                         store=("e", "theta_dot"))
    total = med(batch, 3)
    rows[f"simulate_robot_batch per run ({runs} runs, {threads} threads)"] = total / runs
    ref = simulate_robot(*args, method="Radau", rtol=1e-12, atol=1e-14)
    old = simulate_robot(*args)
    fd = simulate_robot_fast(*args, jacobian="fd")
    fast = simulate_robot_fast(*args)
    via_bdf = simulate_robot_fast(*args, **bdf)
    scale = float(np.abs(ref.q).max())
    agreement = {"simulate_robot vs Radau 1e-12: max |dq| / max |q|": float(np.abs(old.q - ref.q).max()) / scale,
                 "simulate_robot_fast vs Radau 1e-12: max |dq| / max |q|": float(np.abs(fast.q - ref.q).max()) / scale,
                 "simulate_robot_fast vs Radau 1e-12: max |de| / max |e|":
                     float(np.abs(fast.e - ref.e).max() / np.abs(ref.e).max()),
                 "simulate_robot_fast, difference-quotient Jacobian vs Radau 1e-12: max |dq| / max |q|":
                     float(np.abs(fd.q - ref.q).max()) / scale,
                 f"simulate_robot_fast, method='BDF' (rtol {BDF_RTOL:g}) vs Radau 1e-12: max |dq| / max |q|":
                     float(np.abs(via_bdf.q - ref.q).max()) / scale}
    old_t = rows["simulate_robot (LSODA, today)"]
    # what accuracy costs in a single run: looser tolerances, fewer steps (outputs included, as the second row)
    trade = []
    for method, rtol in (("Rodas4P2", 1e-8), ("Rodas4P2", 3e-8), ("Rodas4P2", 1e-7), ("BDF", 1e-8), ("BDF", 1e-9),
                         ("BDF", 3e-10)):
        kw = dict(method=method, rtol=rtol, atol=rtol / 100)
        run = simulate_robot_fast(*args, **kw)
        trade.append({"method": method, "rtol": rtol, "atol": rtol / 100, "steps": int(run.info["steps"]),
                      "nfev": int(run.info["nfev"]),
                      "ms": 1e3 * med(lambda: simulate_robot_fast(*args, threads=threads, **kw), repeat),
                      "max |dq| / max |q| vs Radau 1e-12": float(np.abs(run.q - ref.q).max()) / scale})
    return {"times_s": rows, "speedups_vs_simulate_robot": {k: old_t / v for k, v in rows.items()},
            "per_evaluation_us": kernel_costs(s, c, repeat), "output_loop_ms_per_cpu": cpu_speeds(s, c, repeat), "tolerance_trade": trade, "reference_error": agreement["simulate_robot vs Radau 1e-12: max |dq| / max |q|"],
            "batch_total_s": total, "batch_runs": runs, "threads": threads, "agreement": agreement,
            "fast_steps": int(fast.info["steps"]), "fast_nfev": int(fast.info["nfev"]),
            "fast_nfev_difference_quotient_jacobian": int(fd.info["nfev"]),
            "bdf_rtol": BDF_RTOL, "bdf_steps": int(via_bdf.info["steps"]), "bdf_nfev": int(via_bdf.info["nfev"]),
            "bdf_njev": int(via_bdf.info["njev"]),
            "load_average_1min": round(os.getloadavg()[0], 2)}


#: Tolerance of the compiled BDF rows (``atol = rtol / 100``): within 1e-8 of the tight reference (a tenth
#: of Rodas4P2's tolerance gives about four times its error; see the tolerance rows).
BDF_RTOL = 1e-9


def bdf_integration(s, c, t, rtol):
    """The compiled BDF integration of the Section V run alone (the kernel, no outputs); returns the steps."""
    from dqlib import _bdf_kernel as bk, closedloop as cl

    P, t, _ = cl._single_prepare(s.robot, c, s.q_init, s.x_d, s.B, s.omega, t, "J+B", None)
    Q = np.empty((t.size, P["n"]))
    st = bk.bdf_resume(P["q0"][0], t, cl._params(P, 0), rtol, rtol / 100, cl._initial_step(t), np.inf, 10**6, 2,
                       Q, t.size, bk.bdf_state(P["n"]))
    return st[1]


def cpu_speeds(s, c, repeat):
    """Milliseconds of the Section V run's 10 001 outputs (one thread) pinned to each CPU in turn, median of
    ``repeat`` rounds: the CPUs of a shared virtual machine need not be equally fast, and the two-thread rows
    use both.  Empty where the system cannot pin a thread (``os.sched_setaffinity``)."""
    if not hasattr(os, "sched_setaffinity"):
        return {}
    from dqlib import _loop_kernels as lk, closedloop as cl
    from dqlib.experiment import time_grid

    P, t, _ = cl._single_prepare(s.robot, c, s.q_init, s.x_d, s.B, s.omega, time_grid(10.0, 1e-3), "J+B", None)
    p, n, T = cl._params(P, 0), P["n"], t.size
    Q = np.empty((T, n))
    lk.rodas(P["q0"][0], t, p, cl.FAST_RTOL, cl.FAST_ATOL, cl._initial_step(t), np.inf, 10**6, 2, Q,
             cl._method("Rodas4P2"))
    arrays = (np.empty((T, 8)), np.empty((T, 8)), np.empty((T, n)), np.empty((T, n)))
    cpus = sorted(os.sched_getaffinity(0))
    times = {cpu: [] for cpu in cpus}
    try:
        for _ in range(repeat):
            for cpu in cpus:
                os.sched_setaffinity(0, {cpu})
                start = time.perf_counter()
                lk.outputs_range(Q, t, p, *arrays, True, True, True, True, 0, T)
                times[cpu].append(time.perf_counter() - start)
    finally:
        os.sched_setaffinity(0, cpus)
    return {f"CPU {cpu}": 1e3 * statistics.median(v) for cpu, v in times.items()}


def interleaved_medians(fns, repeat):
    """Median seconds per call of each of ``fns`` (a dict), timed in ``repeat`` rounds of one call each.

    Every round calls all of them in turn, so a slow phase of a shared machine (the reference path
    took anywhere from 0.12 to 0.19 s between runs of the script) slows every row alike, and the
    speed-ups computed from the medians compare runs made side by side.
    """
    for fn in fns.values():
        fn()                                       # warm up (numba dispatch, caches)
    times = {name: [] for name in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) for name, t in times.items()}


def kernel_costs(s, c, repeat, calls=20000):
    """Cost in us of one right-hand side, one closed-form Jacobian and one output point of the compiled loop
    (computed by blocks of points, :mod:`dqlib._lane_kernels`, and one point at a time).

    Each is timed in a compiled loop of ``calls`` evaluations at configurations 1e-9 rad apart (median of
    ``repeat``), at the Section V start, so that the single run's time can be read as steps x stages.
    """
    from numba import njit

    from dqlib import _loop_kernels as lk, closedloop as cl
    from dqlib.experiment import time_grid

    P, _, _ = cl._single_prepare(s.robot, c, s.q_init, s.x_d, s.B, s.omega, time_grid(1.0, 0.1), "J+B", None)
    p = cl._params(P, 0)
    n = s.robot.dof

    @njit
    def rhs_loop(q, p, N):
        w = lk._workspace(n)
        f, d, u = np.empty(n), np.empty(n), np.empty(n)
        for i in range(N):
            q[0] += 1e-9
            lk._rhs(0.1, q, p, w, f, d, u)
        return f[0]

    @njit
    def jacobian_loop(q, p, N):
        w, e = lk._workspace(n), lk._exact_workspace(n)
        f, d, u, Jm = np.empty(n), np.empty(n), np.empty(n), np.empty((n, n))
        lk._rhs(0.1, q, p, w, f, d, u)
        for i in range(N):
            lk._jacobian_at(0.1, p, Jm, e, w, u, d)
        return Jm[0, 0]

    Q = np.ascontiguousarray(s.q_init + 1e-9 * np.arange(calls)[:, None] * np.ones(n))
    t = np.linspace(0.0, 1.0, calls)
    X, E, TD, DW = np.empty((calls, 8)), np.empty((calls, 8)), np.empty((calls, n)), np.empty((calls, n))
    cases = {"right-hand side (chain, law, disturbance direction)":
             lambda: rhs_loop(np.array(s.q_init, dtype=float), p, calls),
             "closed-form Jacobian (re-using the right-hand side's factors)":
             lambda: jacobian_loop(np.array(s.q_init, dtype=float), p, calls),
             "output point (pose, error, law, disturbance velocity)":
             lambda: lk.outputs(Q, t, p, X, E, TD, DW, True, True, True, True),
             "output point, one point at a time (the code the blocks of points reproduce bit for bit)":
             lambda: lk._output_points(Q, t, p, X, E, TD, DW, True, True, True, True, 0, calls, lk._workspace(n),
                                       np.empty(n), np.empty(n))}
    return {name: 1e6 * seconds / calls for name, seconds in interleaved_medians(cases, repeat).items()}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--notebooks", action="store_true",
                        help="also time every notebook, the strict book build and the Section V robot run")
    parser.add_argument("--quick", action="store_true", help="fewer repeats (for a smoke test)")
    parser.add_argument("--project-python", default=str(ROOT / ".venv" / "bin" / "python"),
                        help="interpreter of the project's environment, for --notebooks")
    parser.add_argument("--output", default=str(RESULTS))
    parser.add_argument("--closed-loop-only", action="store_true",
                        help="time only the closed-loop rows and keep the other rows of the results file")
    args = parser.parse_args(argv)
    repeat = 3 if args.quick else 15
    if args.closed_loop_only:
        results = json.loads(Path(args.output).read_text()) if Path(args.output).exists() else {}
        results["closed_loop"] = closed_loop(repeat)
        print(json.dumps(results["closed_loop"], indent=1))
        Path(args.output).write_text(json.dumps(results, indent=1, sort_keys=False) + "\n")
        return

    available = {pkg for pkg in ("dqrobotics", "pytransform3d", "roboticstoolbox-python") if version(pkg)}
    results = {"machine": machine(), "batch": BATCH, "repeat": repeat, "times_s": {}, "extra_times_s": {},
               "not_installed": []}
    for lib, (package, cases) in LIBRARIES.items():
        if package != "dqlib" and package not in available:
            results["not_installed"].append(lib)
            continue
        rng = np.random.default_rng(SEED)
        timed, extra = cases(rng)
        results["times_s"][lib] = {row: median_seconds(fn, items=items, repeat=repeat)
                                   for row, (fn, items) in timed.items()}
        for row, (fn, items) in extra.items():
            results["extra_times_s"][f"{lib}: {row}"] = median_seconds(fn, items=items, repeat=repeat)
        print(f"timed {lib}", file=sys.stderr)

    results["machine"]["load_average_1min_at_end"] = round(os.getloadavg()[0], 2)
    results["agreement_max_abs_diff"] = agreement(np.random.default_rng(SEED + 1), available)
    worst = max(results["agreement_max_abs_diff"].values(), default=0.0)
    # every route rounds O(100) operations on O(1) numbers: 1e-12 is ~5000 eps, far above that, far below a bug
    if worst > 1e-12:
        raise SystemExit(f"libraries disagree: {results['agreement_max_abs_diff']}")
    ours = results["times_s"]["dqlib"]
    results["targets_us"] = {row: {"target": target, "measured": ours[row] * 1e6, "met": ours[row] * 1e6 <= target}
                             for row, target in TARGETS_US.items()}
    results["speedups_vs_dqlib"] = {
        lib: {row: times[row] / ours[row] for row in ROWS if row in times}
        for lib, times in results["times_s"].items() if lib != "dqlib"
    }
    if args.notebooks:
        results["project"] = project_timings(args.project_python)
    elif Path(args.output).exists():
        previous = json.loads(Path(args.output).read_text())
        if "project" in previous:
            results["project"] = previous["project"]
            results["project_note"] = "kept from an earlier run with --notebooks"
    results["closed_loop"] = closed_loop(repeat)
    print(json.dumps(results["closed_loop"], indent=1))
    print_table(results)
    Path(args.output).write_text(json.dumps(results, indent=1, sort_keys=False) + "\n")
    print(f"\nwrote {Path(args.output).relative_to(ROOT) if Path(args.output).is_relative_to(ROOT) else args.output}")


if __name__ == "__main__":
    main()
