"""Compiled closed loops of the robot model (internal; see :mod:`dqlib.closedloop`).

One run is described by a parameter tuple ``p`` (built by :func:`dqlib.closedloop._Run`)::

    p = (dh_t, model_t, mod_t,      # true arm: packed DH table, constant factors, modified DH?
         dh_c, model_c, mod_c,      # the controller's kinematic model (may differ: DH errors)
         same,                      # True when the two are the same arrays (one chain evaluation)
         x_d, T, KT, K,             # law theta' = (T J_c)^+ K T (x_d - x_c), KT = K T
         Tinv,                      # H-(x_d) C8: the invariant error and the "N+Bw" injection
         mode, bvec, freq)          # disturbance: theta'_w(q, t) = cos(freq t) dir(q)

where ``dir(q)`` is, for ``mode`` 0 ("J+B") ``J^+ b``, 1 ("N+Bw") ``(Tinv J)^+ Tinv b``,
2 ("twist-base") ``J^+ vec(0.5 b x)``, 3 ("twist-tool") ``J^+ vec(0.5 x b)``, 4 ("joint") ``b``,
with ``b = B a`` (the disturbance matrix times the cosine's amplitude) and ``J``, ``x`` the true
arm's.  The laws and pseudo-inverses are those of :mod:`dqlib._control_kernels`; the
chain is :func:`dqlib._kernels._chain`.

The integrator is Rodas4 (Hairer & Wanner, *Solving ODEs II*, Sect. IV.7: a stiffly
accurate, L-stable Rosenbrock method of order 4 with an embedded order-3 estimate and
its order-3 dense output), with the Jacobian of the full right-hand side in closed form
(``jac=2``, :func:`_jacobian_at`, which re-uses the chain, the factorisations and the solutions of the
right-hand side just evaluated at the step's start), by forward differences (``jac=0``; Rosenbrock methods
need the exact Jacobian for their order) or the stiff part ``-(T J_c)^+ K T J_t`` only (``jac=1``).  Step control as in
Hairer's RODAS: ``err = rms(k6 / (atol + rtol max(|q0|, |q1|)))``,
``h_new = h min(6, max(0.2, 0.9 err^(-1/4)))``.

As in :mod:`dqlib._control_kernels`, the kernels called per step (``_lu``, ``_lu_solve``, ``_hessian``,
``_dpinv_apply``) have a body ``*_n`` taking the sizes and are called with the literal sizes of a
6-joint arm when they apply (the same operations, so the same bits); those that never allocate are
compiled without reference counting (``NO_NRT``, see :mod:`dqlib._kernels`).

The outputs (pose, error, command and disturbance velocity at every stored point) are computed by blocks of
points on SIMD registers (:mod:`dqlib._lane_kernels`), with the one-point code :func:`_output_points` as the
reference they reproduce bit for bit and the fallback where a pseudo-inverse needs the SVD.
"""

import math

import numpy as np
from numba import njit, prange

from ._control_kernels import (MAX_NORMAL_COND, chol_solve, factor_normal, law_into, matmul_into, pinv_apply,
                               solve_factored)
from ._kernels import NO_NRT, _chain, _dq_mul, _dq_mul_s
from ._lane_kernels import (LANES, lane_chain, lane_matmul, lane_matvec_diff, lane_pinv_apply,
                            lane_workspace)

# Rosenbrock tableaus in the transformed-variable form of Hairer's RODAS (gamma = 0.25, six stages,
# stiffly accurate, error estimate k6).  0: Rodas4 (Hairer & Wanner 1996); 1: Rodas4P (Steinebach 1995),
# 2: Rodas4P2 (Steinebach 2020): the P variants also satisfy the conditions of the Prothero--Robinson
# problem q' = -L (q - g(t)) + g'(t) with L large, which is what a high-gain loop tracking a moving
# quasi-static solution is; Rodas4 loses order there (measured: steps ~ tol^-0.41 instead of tol^-0.25).
_GAMMA = 0.25
_A = np.zeros((3, 6, 5))
_C = np.zeros((3, 6, 5))
_CT = np.zeros((3, 6))
_D = np.zeros((3, 6))
_H = np.zeros((3, 2, 5))


def _tableau(i, a, c, ct, d, hh):
    for r, row in enumerate(a):
        _A[i, r + 1, :len(row)] = row
    _A[i, 5] = _A[i, 4]
    _A[i, 5, 4] = 1.0
    for r, row in enumerate(c):
        _C[i, r + 1, :len(row)] = row
    _CT[i] = ct
    _D[i] = d
    _H[i] = hh


_tableau(0, [[1.544], [0.9466785280815826, 0.2557011698983284],
             [3.314825187068521, 2.896124015972201, 0.9986419139977817],
             [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950]],
         [[-5.6688], [-2.430093356833875, -0.2063599157091915],
          [-0.1073529058151375, -9.594562251023355, -20.47028614809616],
          [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160],
          [8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054]],
         [0.0, 0.386, 0.21, 0.63, 1.0, 1.0], [0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0],
         [[10.12623508344586, -7.487995877610167, -34.80091861555747, -7.992771707568823, 1.025137723295662],
          [-0.6762803392801253, 6.087714651680015, 16.43084320892478, 24.76722511418386, -6.594389125716872]])
_tableau(1, [[3.0], [1.831036793486759, 0.4955183967433795],
             [2.304376582692669, -0.05249275245743001, -1.176798761832782],
             [-7.170454962423024, -4.741636671481785, -16.31002631330971, -1.062004044111401]],
         [[-12.0], [-8.791795173947035, -2.207865586973518],
          [10.81793056857153, 6.780270611428266, 19.5348594464241],
          [34.19095006749676, 15.49671153725963, 54.7476087596413, 14.16005392148534],
          [34.62605830930532, 15.30084976114473, 56.99955578662667, 18.40807009793095, -5.714285714285717]],
         [0.0, 0.75, 0.21, 0.63, 1.0, 1.0], [0.25, -0.5, -0.023504, -0.0362, 0.0, 0.0],
         [[25.09876703708589, 11.62013104361867, 28.49148307714626, -5.664021568594133, 0.0],
          [1.638054557396973, -0.7373619806678748, 8.47791821923899, 15.9925314877952, -1.882352941176471]])
_tableau(2, [[3.0], [0.906377755268814, -0.189707390391685],
             [3.758617027739064, 1.161741776019525, -0.849258085312803],
             [7.089566927282776, 4.573591406461604, -8.423496976860259, -0.959280113459775]],
         [[-12.0], [-6.354581592719008, 0.338972550544623],
          [-8.575016317114033, -7.606483992117508, 12.22499765012482],
          [-5.888975457523102, -8.157396617841821, 24.805546872612922, 12.790401512796979],
          [-4.408651676063871, -6.692003137674639, 24.625568527593117, 16.627521966636085, -5.714285714285718]],
         [0.0, 0.75, 0.321448134013046, 0.519745732277726, 1.0, 1.0],
         [0.25, -0.5, -0.189532918363016, 0.085612108792769, 0.0, 0.0],
         [[-5.323528268423303, -10.042123754867493, 17.175254928256965, -5.079931171878093, -0.016185991706112],
          [6.984505741529879, 6.914061169603662, -0.849178943070653, 18.104410789349338, -3.516963011559032]])
#: Names of the tableaus (the ``method`` codes of :func:`rodas`).
METHODS = ("Rodas4", "Rodas4P", "Rodas4P2")

# Status codes of the integrator.
OK, MAX_STEPS, STEP_TOO_SMALL, NOT_FINITE = 0, 1, 2, 3


@njit(cache=True)
def _workspace(n):
    """``frames, x_t, J_t, x_c, J_c, A, L, u, v, M, L2`` of :func:`_rhs`: after a call they hold the
    poses and Jacobians, the law's ``A = T J_c``, Cholesky factor ``L`` and right-hand side ``u``, and the
    disturbance direction's matrix ``M``, factor ``L2`` and right-hand side ``v`` (reused by
    :func:`_jacobian_at`)."""
    return (np.empty((n, 8)), np.empty(8), np.empty((8, n)), np.empty(8), np.empty((8, n)),
            np.empty((8, n)), np.empty((n, n)), np.empty(8), np.empty(8), np.empty((8, n)), np.empty((n, n)))


@njit(**NO_NRT)
def _finite(v):
    for k in range(v.shape[0]):
        if not math.isfinite(v[k]):
            return False
    return True


@njit(**NO_NRT)
def _chains(q_true, q_meas, p, w, same_q):
    """Evaluate the true arm at ``q_true`` and the controller's model at ``q_meas`` (``same_q``: the same).

    Returns whether both poses are finite (the chain kernel itself does not check: a step that
    overflowed is rejected by the integrator through this flag).
    """
    frames, x_t, J_t, x_c, J_c = w[0], w[1], w[2], w[3], w[4]
    _chain(q_true, p[0], p[1], p[2], frames, x_t, J_t, True)
    if p[6] and same_q:
        for i in range(8):
            x_c[i] = x_t[i]
            for j in range(J_t.shape[1]):
                J_c[i, j] = J_t[i, j]
    else:
        _chain(q_meas, p[3], p[4], p[5], frames, x_c, J_c, True)
    return _finite(x_t) and _finite(x_c)


@njit(**NO_NRT)
def _command(p, w, out):
    """The law at the controller's ``x_c, J_c`` (in ``w``); returns the SVD-fallback count."""
    return law_into(w[3], w[4], p[7], p[8], p[9], w[5], w[6], w[7], out, MAX_NORMAL_COND)


@njit(**NO_NRT)
def _direction_from(mode, b, Tinv, x_t, J_t, Ai, L, v, out):
    """``dir(q)`` from the true arm's ``x_t, J_t`` (array arguments only: no tuple to copy per call)."""
    n = J_t.shape[1]
    if mode == 4:
        for i in range(n):
            out[i] = b[i]
        return 0
    if mode == 1:
        matmul_into(Tinv, J_t, Ai)
        for i in range(8):
            s = 0.0
            for k in range(8):
                s += Tinv[i, k] * b[k]
            v[i] = s
        return pinv_apply(Ai, L, v, out, MAX_NORMAL_COND)
    if mode == 0:
        for i in range(8):
            v[i] = b[i]
    elif mode == 2:
        _dq_mul(b[:8], x_t, v)
        for i in range(8):
            v[i] *= 0.5
    else:
        _dq_mul(x_t, b[:8], v)
        for i in range(8):
            v[i] *= 0.5
    return pinv_apply(J_t, L, v, out, MAX_NORMAL_COND)


@njit(**NO_NRT)
def _direction(p, w, out):
    """``dir(q)`` at the true arm's ``x_t, J_t`` (in ``w``); returns the SVD-fallback count."""
    return _direction_from(p[12], p[13], p[11], w[1], w[2], w[9], w[10], w[8], out)


@njit(**NO_NRT)
def _rhs(t, q, p, w, f, dirv, cmd):
    """``f = cmd(q) + cos(freq t) dir(q)``; ``dirv``, ``cmd`` receive the parts.  Returns (finite, fallbacks).

    The tuples are unpacked here once and the pieces called with arrays only (a call with the
    tuples costs ~0.3 us, as much as the chain).  The law and the disturbance direction factor
    their normal matrices into separate buffers (``L``, ``L2`` of :func:`_workspace`), so that
    :func:`_jacobian_at` can re-use both.
    """
    frames, x_t, J_t, x_c, J_c, A, L, v, v2, Ai, L2 = w
    _chain(q, p[0], p[1], p[2], frames, x_t, J_t, True)
    ok = _finite(x_t)
    if p[6]:
        used = law_into(x_t, J_t, p[7], p[8], p[9], A, L, v, cmd, MAX_NORMAL_COND)
    else:
        _chain(q, p[3], p[4], p[5], frames, x_c, J_c, True)
        ok = _finite(x_c) and ok
        used = law_into(x_c, J_c, p[7], p[8], p[9], A, L, v, cmd, MAX_NORMAL_COND)
    used += _direction_from(p[12], p[13], p[11], x_t, J_t, Ai, L2, v2, dirv)
    c = math.cos(p[14] * t)
    for i in range(q.shape[0]):
        f[i] = cmd[i] + c * dirv[i]
        if not math.isfinite(f[i]):
            ok = False
    return ok, used


@njit(**NO_NRT)
def _lu(M, piv):
    """LU with partial pivoting in place; False if singular."""
    if M.shape[0] == 6:
        return _lu_n(M, piv, 6)
    return _lu_n(M, piv, M.shape[0])


@njit(cache=True, inline="always")
def _lu_n(M, piv, n):
    for k in range(n):
        p = k
        big = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > big:
                big = abs(M[i, k])
                p = i
        piv[k] = p
        if big == 0.0:
            return False
        if p != k:
            for j in range(n):
                tmp = M[k, j]
                M[k, j] = M[p, j]
                M[p, j] = tmp
        for i in range(k + 1, n):
            M[i, k] /= M[k, k]
            m = M[i, k]
            for j in range(k + 1, n):
                M[i, j] -= m * M[k, j]
    return True


@njit(**NO_NRT)
def _lu_solve(M, piv, b):
    if M.shape[0] == 6:
        _lu_solve_n(M, piv, b, 6)
    else:
        _lu_solve_n(M, piv, b, M.shape[0])


@njit(cache=True, inline="always")
def _lu_solve_n(M, piv, b, n):
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= M[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= M[i, j] * b[j]
        b[i] = s / M[i, i]


@njit(**NO_NRT)
def _hessian(x, J, line, col, tmp, H):
    """``H[:, i, j] = d J[:, i] / d q_j`` of a chain with pose ``x`` and Jacobian ``J``.

    Column ``i`` of the pose Jacobian is ``0.5 l_i x`` with ``l_i = 2 J_i x*`` the joint's
    line (screw axis) in the world frame.  Joint ``j`` before ``i`` turns ``l_i`` about
    ``l_j`` (``d l_i / d q_j = 0.5 (l_j l_i - l_i l_j)``), a later one leaves it fixed, so
    ``d J_i / d q_j = 0.25 l_a l_b x = 0.5 l_a J_b`` with ``a = min(i, j)``, ``b = max(i, j)``
    (symmetric, as a Hessian must be).  ``line`` is (n, 8) workspace.
    """
    if J.shape[1] == 6:
        _hessian_n(x, J, line, col, tmp, H, 6)
    else:
        _hessian_n(x, J, line, col, tmp, H, J.shape[1])


@njit(cache=True, inline="always")
def _hessian_n(x, J, line, col, tmp, H, n):
    xc = tmp
    xc[0] = x[0]
    xc[4] = x[4]
    for k in (1, 2, 3, 5, 6, 7):
        xc[k] = -x[k]
    for i in range(n):
        for k in range(8):
            col[k] = J[k, i]
        _dq_mul(col, xc, line[i])
        for k in range(8):
            line[i, k] *= 2.0
    for b in range(n):
        for k in range(8):
            col[k] = J[k, b]
        for a in range(b + 1):
            _dq_mul(line[a], col, xc)
            for k in range(8):
                H[k, a, b] = 0.5 * xc[k]
                H[k, b, a] = 0.5 * xc[k]


@njit(**NO_NRT)
def _dpinv_apply(M, L, H, Mleft, v, dv, g, out, r, s, y, hv):
    """``out[:, j] = d (M^+ v) / d q_j`` for ``M = Mleft J`` (``Mleft`` None-like: identity when 0-size).

    With ``g = M^+ v`` (given), ``r = v - M g`` and ``dM_j = Mleft H[:, :, j]``:
    ``d g = (M^T M)^-1 (M^T (dv_j - dM_j g) + dM_j^T r)`` (the derivative of the
    normal-equations solution; ``L`` is the Cholesky factor of ``M^T M``).  ``dv`` (8, n)
    holds ``d v / d q_j`` in its columns.
    """
    m, n = M.shape
    if m == 8 and n == 6:
        _dpinv_apply_n(M, L, H, Mleft, v, dv, g, out, r, s, y, hv, 8, 6)
    else:
        _dpinv_apply_n(M, L, H, Mleft, v, dv, g, out, r, s, y, hv, m, n)


@njit(cache=True, inline="always")
def _dpinv_apply_n(M, L, H, Mleft, v, dv, g, out, r, s, y, hv, m, n):
    ident = Mleft.shape[0] == 0
    for i in range(m):
        acc = v[i]
        for k in range(n):
            acc -= M[i, k] * g[k]
        r[i] = acc
    # s = Mleft^T r, so that dM_j^T r = H_j^T s
    for i in range(8):
        if ident:
            s[i] = r[i]
        else:
            acc = 0.0
            for k in range(8):
                acc += Mleft[k, i] * r[k]
            s[i] = acc
    for j in range(n):
        for i in range(8):
            acc = 0.0
            for k in range(n):
                acc += H[i, k, j] * g[k]
            hv[i] = acc                       # H_j g
        for i in range(8):
            if ident:
                acc = hv[i]
            else:
                acc = 0.0
                for k in range(8):
                    acc += Mleft[i, k] * hv[k]
            r[i] = dv[i, j] - acc              # dv_j - dM_j g (r is free again once s is formed)
        for c in range(n):
            acc = 0.0
            for i in range(8):
                acc += M[i, c] * r[i] + H[i, c, j] * s[i]
            y[c] = acc
        chol_solve(L, y)
        for c in range(n):
            out[c, j] = y[c]


@njit(**NO_NRT)
def _jacobian_at(t, p, Jm, e, w, g_law, g_dir):
    """``d f / d q`` in closed form (see :func:`_hessian`, :func:`_dpinv_apply`) at the state of the last
    :func:`_rhs` call, whose poses, Jacobians, factors and right-hand sides (in ``w``) and solutions
    (``g_law``: its ``cmd``; ``g_dir``: its ``dirv``) it reuses.  That call must not have fallen back
    to the SVD (its factors would be missing).  ``e`` is the workspace tuple of :func:`_exact_workspace`.

    Returns False when a normal matrix is (nearly) singular, e.g. a redundant arm, whose ``J^T J``
    is singular everywhere: the caller then uses forward differences.
    """
    H_t, H_c, line, dv, r, s, y, hv, col, tmp8, out, empty = e
    frames, x_t, J_t, x_c, J_c, A, L, u, v, Ai, L2 = w
    n = J_t.shape[1]
    _hessian(x_t, J_t, line, col, tmp8, H_t)
    if p[6]:
        Jc_, Hc_ = J_t, H_t
    else:
        _hessian(x_c, J_c, line, col, tmp8, H_c)
        Jc_, Hc_ = J_c, H_c
    T, KT, Tinv, mode, bvec = p[8], p[9], p[11], p[12], p[13]
    # the law g = (T J_c)^+ u, u = KT (x_d - x_c): du/dq_j = -KT J_c[:, j]
    matmul_into(KT, Jc_, dv)
    for i in range(8):
        for j in range(n):
            dv[i, j] = -dv[i, j]
    _dpinv_apply(A, L, Hc_, T, u, dv, g_law, Jm, r, s, y, hv)
    if mode == 4:
        return True
    c0 = math.cos(p[14] * t)
    if c0 == 0.0:
        return True
    # the disturbance direction M^+ v at the true arm (M = Tinv J_t for "N+Bw", else J_t)
    for j in range(n):
        if mode == 2 or mode == 3:
            for k in range(8):
                col[k] = J_t[k, j]
            if mode == 2:
                _dq_mul(bvec[:8], col, tmp8)
            else:
                _dq_mul(col, bvec[:8], tmp8)
            for k in range(8):
                dv[k, j] = 0.5 * tmp8[k]
        else:
            for k in range(8):
                dv[k, j] = 0.0
    if mode == 1:
        _dpinv_apply(Ai, L2, H_t, Tinv, v, dv, g_dir, out, r, s, y, hv)
    else:
        _dpinv_apply(J_t, L2, H_t, empty, v, dv, g_dir, out, r, s, y, hv)
    for i in range(n):
        for j in range(n):
            Jm[i, j] += c0 * out[i, j]
    return True


@njit(cache=True)
def _jacobian_exact(t, q, p, Jm, e):
    """:func:`_jacobian_at` at ``(t, q)`` (evaluating the right-hand side there first); False if not possible."""
    n = q.shape[0]
    w = _workspace(n)
    f = np.empty(n)
    dirv = np.empty(n)
    cmd = np.empty(n)
    ok, used = _rhs(t, q, p, w, f, dirv, cmd)
    return ok and used == 0 and _jacobian_at(t, p, Jm, e, w, cmd, dirv)


@njit(cache=True)
def _exact_workspace(n):
    # the last entry is the (0, 8) "no left factor" of _dpinv_apply
    return (np.empty((8, n, n)), np.empty((8, n, n)), np.empty((n, 8)), np.empty((8, n)), np.empty(8), np.empty(8),
            np.empty(n), np.empty(8), np.empty(8), np.empty(8), np.empty((n, n)), np.empty((0, 8)))


@njit(cache=True)
def _jacobian(t, q, f0, p, w, Jm, mode):
    """``d f / d q`` by forward differences (``mode`` 0) or its stiff part (``mode`` 1)."""
    n = q.shape[0]
    if mode == 1:
        # w holds x, J at q from the last _rhs(t, q) call
        A, L = w[5], w[6]
        matmul_into(p[8], w[2] if p[6] else w[4], A)
        R = p[10] @ (p[8] @ w[2])
        col = np.empty(n)
        if factor_normal(A, L, MAX_NORMAL_COND):
            for j in range(n):
                solve_factored(A, L, np.ascontiguousarray(R[:, j]), col)
                for i in range(n):
                    Jm[i, j] = -col[i]
        else:
            Jm[:, :] = -(np.linalg.pinv(A) @ R)
        return 0
    qq = q.copy()
    f1 = np.empty(n)
    d1 = np.empty(n)
    c1 = np.empty(n)
    used = 0
    for j in range(n):
        dq = 1.4901161193847656e-08 * max(1.0, abs(q[j]))
        qq[j] = q[j] + dq
        dq = qq[j] - q[j]
        ok, u = _rhs(t, qq, p, w, f1, d1, c1)
        used += u
        for i in range(n):
            Jm[i, j] = (f1[i] - f0[i]) / dq
        qq[j] = q[j]
    return used


#: Length of the state vector of :func:`rodas_resume` before ``y``.
STATE_HEAD = 9


@njit(cache=True)
def rodas(q0, t_eval, p, rtol, atol, h0, max_step, max_steps, jac_mode, Q, method):
    """Integrate ``q' = f(t, q)`` from ``t_eval[0]``; ``Q[k] = q(t_eval[k])`` by the dense output.

    Returns ``(status, steps, rejected, nfev, njev, fallbacks, t_reached)``.
    """
    S = np.zeros(STATE_HEAD + q0.shape[0])
    return rodas_resume(q0, t_eval, p, rtol, atol, h0, max_step, max_steps, jac_mode, Q, method,
                        t_eval.shape[0], S)


@njit(cache=True, nogil=True)
def rodas_resume(q0, t_eval, p, rtol, atol, h0, max_step, max_steps, jac_mode, Q, method, k_stop, S):
    """:func:`rodas`, stopping after the first accepted step that fills ``Q[k_stop - 1]``.

    ``S`` carries the state between calls: zeros to start at ``(t_eval[0], q0)``; after a return,
    ``t, h, steps, rejected, nfev, njev, fallbacks, next output, started`` and ``y``.  Called again
    with the same ``S`` it continues with the very steps one call would take: at a stop the step was
    just accepted, so everything else (the right-hand side and the Jacobian at ``y``) is recomputed
    from ``(t, y)``, bit for bit (that repeated evaluation is not counted in ``nfev``).
    """
    n = q0.shape[0]
    w = _workspace(n)
    ew = _exact_workspace(n)
    T = t_eval.shape[0]
    t_end = t_eval[T - 1]
    f0 = np.empty(n)
    dirv = np.empty(n)
    cmd = np.empty(n)
    fy = np.empty(n)
    yn = np.empty(n)
    u = np.empty(n)
    rhs = np.empty(n)
    ft = np.empty(n)
    k = np.empty((6, n))
    Jm = np.empty((n, n))
    E = np.empty((n, n))
    piv = np.empty(n, dtype=np.int64)
    d2 = np.empty(n)
    d3 = np.empty(n)
    freq = p[14]
    A_, C_, CT_, D_, H_ = _A[method], _C[method], _CT[method], _D[method], _H[method]
    status = OK
    if S[8] == 0.0:
        t = t_eval[0]
        y = q0.copy()
        Q[0] = y
        h = min(h0, max_step, t_end - t)
        steps = rejected = njev = used = 0
        nfev = 1
        out_k = 1
        ok, uu = _rhs(t, y, p, w, f0, dirv, cmd)
        used += uu
    else:
        t, h = S[0], S[1]
        steps, rejected, nfev, njev, used, out_k = (int(S[2]), int(S[3]), int(S[4]), int(S[5]), int(S[6]),
                                                    int(S[7]))
        y = S[STATE_HEAD:].copy()
        ok, uu = _rhs(t, y, p, w, f0, dirv, cmd)
    last_used = uu          # the Jacobian reuses this evaluation's factors unless it fell back to the SVD
    if not ok:
        return NOT_FINITE, steps, rejected, nfev, njev, used, t
    need_jac = True
    while t < t_end and out_k < k_stop:
        if steps + rejected >= max_steps:
            status = MAX_STEPS
            break
        if h < 1e-14 * max(1.0, abs(t)):
            status = STEP_TOO_SMALL
            break
        last = False
        if t + h >= t_end or t + 1.0001 * h >= t_end:
            h = t_end - t
            last = True
        if need_jac:
            njev += 1
            if not (jac_mode == 2 and last_used == 0 and _jacobian_at(t, p, Jm, ew, w, cmd, dirv)):
                used += _jacobian(t, y, f0, p, w, Jm, 1 if jac_mode == 1 else 0)
                nfev += 0 if jac_mode == 1 else n
            s = -freq * math.sin(freq * t)
            for i in range(n):
                ft[i] = s * dirv[i]   # d f / d t (the disturbance's cosine)
        fac = 1.0 / (h * _GAMMA)
        for i in range(n):
            for j in range(n):
                E[i, j] = -Jm[i, j]
            E[i, i] += fac
        if not _lu(E, piv):
            h *= 0.5
            rejected += 1
            continue
        good = True
        for s_ in range(6):
            if s_ == 0:
                for i in range(n):
                    rhs[i] = f0[i] + h * D_[0] * ft[i]
            else:
                for i in range(n):
                    acc = y[i]
                    for j in range(s_):
                        acc += A_[s_, j] * k[j, i]
                    u[i] = acc
                ok, uu = _rhs(t + CT_[s_] * h, u, p, w, fy, dirv, cmd)
                used += uu
                nfev += 1
                if not ok:
                    good = False
                    break
                for i in range(n):
                    acc = fy[i] + h * D_[s_] * ft[i]
                    for j in range(s_):
                        acc += (C_[s_, j] / h) * k[j, i]
                    rhs[i] = acc
            _lu_solve(E, piv, rhs)
            for i in range(n):
                k[s_, i] = rhs[i]
        err = 0.0
        if good:
            for i in range(n):
                yn[i] = u[i] + k[5, i]
                sc = atol + rtol * max(abs(y[i]), abs(yn[i]))
                r = k[5, i] / sc
                err += r * r
                if not math.isfinite(yn[i]):
                    good = False
            err = math.sqrt(err / n)
        if not good or not math.isfinite(err):
            h *= 0.25
            rejected += 1
            need_jac = False
            continue
        factor = min(6.0, max(0.2, 0.9 * err ** -0.25)) if err > 0 else 6.0
        if err <= 1.0:
            # accepted: dense output onto the grid points in (t, t + h]
            for i in range(n):
                d2[i] = 0.0
                d3[i] = 0.0
                for j in range(5):
                    d2[i] += H_[0, j] * k[j, i]
                    d3[i] += H_[1, j] * k[j, i]
            t_new = t_end if last else t + h
            while out_k < T and t_eval[out_k] <= t_new:
                th = (t_eval[out_k] - t) / h
                th1 = 1.0 - th
                for i in range(n):
                    Q[out_k, i] = th1 * y[i] + th * (yn[i] + th1 * (d2[i] + th * d3[i]))
                out_k += 1
            t = t_new
            for i in range(n):
                y[i] = yn[i]
            steps += 1
            ok, uu = _rhs(t, y, p, w, f0, dirv, cmd)
            used += uu
            last_used = uu
            nfev += 1
            if not ok:
                status = NOT_FINITE
                break
            need_jac = True
            h = min(h * factor, max_step)
        else:
            rejected += 1
            need_jac = False
            h *= min(1.0, factor)
    if status == OK and t >= t_end and out_k < T:
        Q[T - 1] = y
        out_k = T
    S[0], S[1], S[2], S[3], S[4], S[5], S[6], S[7], S[8] = t, h, steps, rejected, nfev, njev, used, out_k, 1.0
    S[STATE_HEAD:] = y
    return status, steps, rejected, nfev, njev, used, t


@njit(cache=True)
def outputs(Q, t_eval, p, X, E, TD, DW, store_x, store_e, store_td, store_dw):
    """The true pose, invariant error, command and disturbance velocity at the stored ``Q``."""
    return outputs_range(Q, t_eval, p, X, E, TD, DW, store_x, store_e, store_td, store_dw, 0, Q.shape[0])


@njit(cache=True, nogil=True)
def outputs_range(Q, t_eval, p, X, E, TD, DW, store_x, store_e, store_td, store_dw, k0, k1):
    """:func:`outputs` at the points ``k0 <= k < k1`` only (releases the GIL).

    Computed a block of points at a time (:func:`_output_points_lanes`): the same bits as
    :func:`_output_points`, the one-point code, in about half the time (the performance page has both).
    """
    n = Q.shape[1]
    return _output_points_lanes(Q, t_eval, p, X, E, TD, DW, store_x, store_e, store_td, store_dw, k0, k1,
                                _workspace(n), np.empty(n), np.empty(n), lane_workspace(n))


@njit(**NO_NRT)
def _output_points_lanes(Q, t_eval, p, X, E, TD, DW, store_x, store_e, store_td, store_dw, k0, k1, w, cmd, dirv,
                         lw):
    """:func:`_output_points` by blocks of ``LANES`` points (:mod:`dqlib._lane_kernels`); a point whose
    pseudo-inverse needs the SVD is recomputed by :func:`_output_points`.  Returns the SVD-fallback count."""
    CSD, Pa, Pb, F, XL, JL, XC, JC, V, A, L, U, D, S, flags = lw
    n = Q.shape[1]
    used = 0
    if not (store_x or store_e or store_td or store_dw):
        return used
    x_d, T, KT, Tinv, mode, bvec, freq = p[7], p[8], p[9], p[11], p[12], p[13], p[14]
    true_jacobian = store_dw or (store_td and p[6])
    # Every block is computed on all LANES lanes (the last rows repeated past k1): with the lane count
    # a compile-time constant the lane loops run twice as fast as with a run-time count (measured).
    nl = LANES
    for b0 in range(k0, k1, LANES):
        valid = min(LANES, k1 - b0)
        for l in range(nl):
            flags[2 * LANES + l] = 0.0
        lane_chain(Q, b0, k1 - 1, nl, p[0], p[1], p[2], CSD, Pa, Pb, F, XL, JL, true_jacobian)
        if store_x:
            _scatter(XL, X, b0, valid, 8)
        if store_e:
            lane_matvec_diff(Tinv, x_d, XL, V, nl)
            _scatter(V, E, b0, valid, 8)
        if store_td:
            if p[6]:
                lane_matvec_diff(KT, x_d, XL, V, nl)
                lane_matmul(T, JL, A, n, nl)
            else:
                lane_chain(Q, b0, k1 - 1, nl, p[3], p[4], p[5], CSD, Pa, Pb, F, XC, JC, True)
                lane_matvec_diff(KT, x_d, XC, V, nl)
                lane_matmul(T, JC, A, n, nl)
            lane_pinv_apply(A, V, U, L, D, S, flags, MAX_NORMAL_COND, n, nl)
            _scatter(U, TD, b0, valid, n)
        if store_dw:
            if mode == 4:
                for i in range(n):
                    for l in range(nl):
                        U[i * LANES + l] = bvec[i]
            else:
                _direction_vector(mode, bvec, Tinv, XL, V, nl)
                if mode == 1:
                    lane_matmul(Tinv, JL, A, n, nl)
                    lane_pinv_apply(A, V, U, L, D, S, flags, MAX_NORMAL_COND, n, nl)
                else:
                    lane_pinv_apply(JL, V, U, L, D, S, flags, MAX_NORMAL_COND, n, nl)
            for l in range(valid):
                c = math.cos(freq * t_eval[b0 + l])
                for i in range(n):
                    DW[b0 + l, i] = c * U[i * LANES + l]
        for l in range(valid):
            if flags[2 * LANES + l] != 0.0:
                used += _output_points(Q, t_eval, p, X, E, TD, DW, store_x, store_e, store_td, store_dw,
                                       b0 + l, b0 + l + 1, w, cmd, dirv)
    return used


@njit(cache=True, inline="always")
def _scatter(B, out, b0, nl, rows):
    # lane buffer B (rows, LANES) -> out[b0 + l, :rows]
    for l in range(nl):
        for i in range(rows):
            out[b0 + l, i] = B[i * LANES + l]


@njit(cache=True, inline="always")
def _direction_vector(mode, b, Tinv, XL, V, nl):
    """The vector ``v`` of ``dir = A^+ v`` (:func:`_direction_from`) in lanes, for modes 0 to 3."""
    if mode == 1:
        for i in range(8):
            s = 0.0
            for k in range(8):
                s += Tinv[i, k] * b[k]
            for l in range(nl):
                V[i * LANES + l] = s
    elif mode == 0:
        for i in range(8):
            for l in range(nl):
                V[i * LANES + l] = b[i]
    else:
        for l in range(nl):
            x0, x1, x2, x3 = XL[l], XL[LANES + l], XL[2 * LANES + l], XL[3 * LANES + l]
            x4, x5, x6, x7 = XL[4 * LANES + l], XL[5 * LANES + l], XL[6 * LANES + l], XL[7 * LANES + l]
            if mode == 2:
                r = _dq_mul_s(b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7], x0, x1, x2, x3, x4, x5, x6, x7)
            else:
                r = _dq_mul_s(x0, x1, x2, x3, x4, x5, x6, x7, b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7])
            for i in range(8):
                V[i * LANES + l] = r[i] * 0.5


@njit(**NO_NRT)
def _output_points(Q, t_eval, p, X, E, TD, DW, store_x, store_e, store_td, store_dw, k0, k1, w, cmd, dirv):
    n = Q.shape[1]
    frames, x_t, J_t, x_c, J_c, A, L, u, v, M, L2 = w
    used = 0
    if not (store_x or store_e or store_td or store_dw):
        return used                 # nothing asked for (a batch with store=()): no chain either
    x_d, T, KT, Tinv, mode, bvec, freq = p[7], p[8], p[9], p[11], p[12], p[13], p[14]
    # the pose alone unless a velocity is asked for (with its Jacobian the chain costs half as much again)
    true_jacobian = store_dw or (store_td and p[6])
    for k in range(k0, k1):
        q = Q[k]
        _chain(q, p[0], p[1], p[2], frames, x_t, J_t, true_jacobian)
        if store_x:
            for i in range(8):
                X[k, i] = x_t[i]
        if store_e:
            for i in range(8):
                s = 0.0
                for j in range(8):
                    s += Tinv[i, j] * (x_d[j] - x_t[j])
                E[k, i] = s
        if store_td:
            if p[6]:
                used += law_into(x_t, J_t, x_d, T, KT, A, L, u, cmd, MAX_NORMAL_COND)
            else:
                _chain(q, p[3], p[4], p[5], frames, x_c, J_c, True)
                used += law_into(x_c, J_c, x_d, T, KT, A, L, u, cmd, MAX_NORMAL_COND)
            for i in range(n):
                TD[k, i] = cmd[i]
        if store_dw:
            used += _direction_from(mode, bvec, Tinv, x_t, J_t, M, L2, v, dirv)
            c = math.cos(freq * t_eval[k])
            for i in range(n):
                DW[k, i] = c * dirv[i]
    return used


@njit(cache=True)
def run_one(q0, t_eval, p, rtol, atol, h0, max_step, max_steps, jac_mode, Q, X, E, TD, DW, flags, method):
    st = rodas(q0, t_eval, p, rtol, atol, h0, max_step, max_steps, jac_mode, Q, method)
    used = st[5]
    if st[0] == OK:
        used += outputs(Q, t_eval, p, X, E, TD, DW, flags[0], flags[1], flags[2], flags[3])
    return st[0], st[1], st[2], st[3], st[4], used, st[6]


def _batch_impl(q0, t_eval, dh_t, model_t, mod_t, dh_c, model_c, mod_c, same, x_d, T, KT, K, Tinv, mode,
                bvec, freq, rtol, atol, h0, max_step, max_steps, jac_mode, Q, X, E, TD, DW, flags, idx, stats, method):
    N = q0.shape[0]
    for r in prange(N):
        p = (dh_t[r], model_t[r], mod_t, dh_c[r], model_c[r], mod_c, same, x_d[r], T[r], KT[r], K[r], Tinv[r],
             mode, bvec[r], freq[r])
        st = run_one(q0[r], t_eval, p, rtol, atol, h0, max_step, max_steps, jac_mode, Q[r],
                     X[idx[0, r]], E[idx[1, r]], TD[idx[2, r]], DW[idx[3, r]], flags, method)
        stats[r, 0] = st[0]
        stats[r, 1] = st[1]
        stats[r, 2] = st[2]
        stats[r, 3] = st[3]
        stats[r, 4] = st[4]
        stats[r, 5] = st[5]
        stats[r, 6] = st[6]


run_batch = njit(cache=True, parallel=True)(_batch_impl)


# --- sampled-data loops -------------------------------------------------------------------------------

@njit(cache=True)
def _splitmix(x):
    x = (x + np.uint64(0x9E3779B97F4A7C15))
    z = x
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x, z ^ (z >> np.uint64(31))


@njit(cache=True)
def _normal(state):
    """A standard normal draw (Box--Muller on two splitmix64 uniforms); returns (state, value)."""
    state, a = _splitmix(state)
    state, b = _splitmix(state)
    u1 = ((a >> np.uint64(11)) + np.uint64(1)) * (1.0 / 9007199254740993.0)
    u2 = (b >> np.uint64(11)) * (1.0 / 9007199254740992.0)
    return state, math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True)
def sampled_one(q0, h, steps, p, delay, limit, hold, substeps, noise, seed, Q, X, E, TD, DW, flags):
    """The period-``h`` loop: ``u_k = sat(law(fkm_c(theta_k + noise_k)))``, applied ``delay`` periods later.

    ``hold`` 0 ("euler"): ``theta_{k+1} = theta_k + h (u_{k-d} + cos(freq t_k) dir(theta_k))``;
    ``hold`` 1 ("zoh"): ``theta' = u_{k-d} + cos(freq t) dir(theta)`` on ``[t_k, t_k + h]`` by ``substeps``
    classical Runge--Kutta steps (the arm between samples has no feedback, so it is not stiff).
    ``TD[k]`` is the joint velocity command applied over period ``k``.  Returns (status, fallbacks, k_reached).
    """
    n = q0.shape[0]
    w = _workspace(n)
    q = q0.copy()
    qm = np.empty(n)
    cmd = np.empty(n)
    dirv = np.empty(n)
    buf = np.zeros((delay + 1, n))
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    qs = np.empty(n)
    used = 0
    state = np.uint64(seed)
    freq = p[14]
    Tinv = p[11]
    x_d = p[7]
    for k in range(steps + 1):
        t = k * h
        for i in range(n):
            qm[i] = q[i]
        if noise > 0.0:
            for i in range(n):
                state, z = _normal(state)
                qm[i] += noise * z
        ok = _chains(q, qm, p, w, noise == 0.0)
        if not ok:
            return NOT_FINITE, used, k
        used += _command(p, w, cmd)
        for i in range(n):
            c = cmd[i]
            if limit[i] > 0.0:
                c = min(limit[i], max(-limit[i], c))
            buf[k % (delay + 1), i] = c
        slot = (k - delay) % (delay + 1)
        applied = buf[slot] if k >= delay else buf[slot] * 0.0
        Q[k] = q
        if flags[0]:
            X[k] = w[1]
        if flags[1]:
            for i in range(8):
                s = 0.0
                for j in range(8):
                    s += Tinv[i, j] * (x_d[j] - w[1][j])
                E[k, i] = s
        used += _direction(p, w, dirv)
        if flags[2]:
            TD[k] = applied
        if flags[3]:
            c0 = math.cos(freq * t)
            for i in range(n):
                DW[k, i] = c0 * dirv[i]
        if k == steps:
            break
        if hold == 0:
            c0 = math.cos(freq * t)
            for i in range(n):
                q[i] += h * (applied[i] + c0 * dirv[i])
        else:
            hs = h / substeps
            for sstep in range(substeps):
                ts = t + sstep * hs
                # k1 at q: dirv is current for the first substep only
                if sstep > 0:
                    _chains(q, q, p, w, True)
                    used += _direction(p, w, dirv)
                c = math.cos(freq * ts)
                for i in range(n):
                    k1[i] = applied[i] + c * dirv[i]
                    qs[i] = q[i] + 0.5 * hs * k1[i]
                _chains(qs, qs, p, w, True)
                used += _direction(p, w, dirv)
                c = math.cos(freq * (ts + 0.5 * hs))
                for i in range(n):
                    k2[i] = applied[i] + c * dirv[i]
                    qs[i] = q[i] + 0.5 * hs * k2[i]
                _chains(qs, qs, p, w, True)
                used += _direction(p, w, dirv)
                for i in range(n):
                    k3[i] = applied[i] + c * dirv[i]
                    qs[i] = q[i] + hs * k3[i]
                _chains(qs, qs, p, w, True)
                used += _direction(p, w, dirv)
                c = math.cos(freq * (ts + hs))
                for i in range(n):
                    k4[i] = applied[i] + c * dirv[i]
                    q[i] += hs / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for i in range(n):
            if not math.isfinite(q[i]) or abs(q[i]) > 1e12:
                return NOT_FINITE, used, k + 1
    return OK, used, steps


def _sampled_batch_impl(q0, h, steps, dh_t, model_t, mod_t, dh_c, model_c, mod_c, same, x_d, T, KT, K, Tinv,
                        mode, bvec, freq, delay, limit, hold, substeps, noise, seed, Q, X, E, TD, DW, flags,
                        idx, stats):
    N = q0.shape[0]
    for r in prange(N):
        p = (dh_t[r], model_t[r], mod_t, dh_c[r], model_c[r], mod_c, same, x_d[r], T[r], KT[r], K[r], Tinv[r],
             mode, bvec[r], freq[r])
        st = sampled_one(q0[r], h, steps, p, delay, limit[r], hold, substeps, noise[r], seed[r], Q[r],
                         X[idx[0, r]], E[idx[1, r]], TD[idx[2, r]], DW[idx[3, r]], flags)
        stats[r, 0] = st[0]
        stats[r, 1] = st[1]
        stats[r, 2] = st[2]


sampled_batch = njit(cache=True, parallel=True)(_sampled_batch_impl)
