"""Compiled inner loops of the dual-quaternion product and the serial-chain kinematics (numba).

These are the only compiled functions in :mod:`dqlib`, kept because they pay:
the chain (``fkm`` + ``pose_jacobian`` of a 6-joint arm in ~1 us per call and
~0.4 us per configuration of a batch, against ~50 us in NumPy) and the batched
product (~0.04 us per item against ~0.8 us for ``H+(a) vec(b)`` in NumPy).
They take C-contiguous ``float64`` arrays whose shapes and finiteness
:mod:`dqlib.algebra` and :mod:`dqlib.kinematics` have already checked (with
NumPy, in :mod:`dqlib._validation`), and write into output arrays allocated by
the caller (cheaper than returning new arrays from numba).

The NumPy functions of :mod:`dqlib.algebra` are the reference these kernels
are tested against.

Kernels that neither allocate nor return arrays are compiled with ``NO_NRT``:
without numba's reference counting (NRT) a call no longer increments and
decrements the count of every array it receives (an atomic operation each; the
closed loop's right-hand side took 35 of them per call, 1.3 against 0.8 us).
Numba refuses to compile an allocation in such a kernel, so the option cannot
hide a leak.  The loops below copy element by element for the same reason (a
slice assignment may allocate a temporary).
"""

import math

import numpy as np
from numba import njit

#: ``njit`` options of the kernels that never allocate (see the module docstring).
NO_NRT = {"cache": True, "_nrt": False}


@njit(cache=True, inline="always")
def _qmul(p0, p1, p2, p3, q0, q1, q2, q3):
    # Hamilton product of p = p0 + p1 i + p2 j + p3 k and q.
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0)


@njit(cache=True, inline="always")
def _pure_qmul(p1, p2, p3, q0, q1, q2, q3):
    # (p1 i + p2 j + p3 k) q: the Hamilton product with a pure quaternion.
    return (-p1 * q1 - p2 * q2 - p3 * q3,
            p1 * q0 + p2 * q3 - p3 * q2,
            -p1 * q3 + p2 * q0 + p3 * q1,
            p1 * q2 - p2 * q1 + p3 * q0)


@njit(cache=True, inline="always")
def _dq_mul(a, b, out):
    # (aP + eps aD)(bP + eps bD) = aP bP + eps (aP bD + aD bP); out may alias a or b.
    w, x, y, z = _qmul(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3])
    w1, x1, y1, z1 = _qmul(a[0], a[1], a[2], a[3], b[4], b[5], b[6], b[7])
    w2, x2, y2, z2 = _qmul(a[4], a[5], a[6], a[7], b[0], b[1], b[2], b[3])
    out[0], out[1], out[2], out[3] = w, x, y, z
    out[4], out[5], out[6], out[7] = w1 + w2, x1 + x2, y1 + y2, z1 + z2


@njit(cache=True)
def dq_mul_many(a, b, out):
    """``out[i] = a[i] b[i]`` for ``(B, 8)`` arrays."""
    for i in range(a.shape[0]):
        _dq_mul(a[i], b[i], out[i])


@njit(cache=True, inline="always")
def _zmul(p0, p1, p2, p3, c, s):
    # p (c + s k): the Hamilton product with a quaternion about z, written out.
    return p0 * c - p3 * s, p1 * c + p2 * s, p2 * c - p1 * s, p3 * c + p0 * s


@njit(cache=True, inline="always")
def _dq_mul_s(a0, a1, a2, a3, a4, a5, a6, a7, b0, b1, b2, b3, b4, b5, b6, b7):
    # _dq_mul on scalars (the same operations in the same order).
    w, x, y, z = _qmul(a0, a1, a2, a3, b0, b1, b2, b3)
    w1, x1, y1, z1 = _qmul(a0, a1, a2, a3, b4, b5, b6, b7)
    w2, x2, y2, z2 = _qmul(a4, a5, a6, a7, b0, b1, b2, b3)
    return w, x, y, z, w1 + w2, x1 + x2, y1 + y2, z1 + z2


@njit(cache=True, inline="always")
def _z_screw_s(a0, a1, a2, a3, a4, a5, a6, a7, c, s, dd):
    # a rotz(th) transz(dd) with c = cos(th/2), s = sin(th/2): the screw is
    # (c + s k) + eps (dd/2)(-s + c k), so half of the general product's terms vanish.
    e, f = -0.5 * dd * s, 0.5 * dd * c
    w, x, y, z = _zmul(a0, a1, a2, a3, c, s)
    w1, x1, y1, z1 = _zmul(a0, a1, a2, a3, e, f)
    w2, x2, y2, z2 = _zmul(a4, a5, a6, a7, c, s)
    return w, x, y, z, w1 + w2, x1 + x2, y1 + y2, z1 + z2


@njit(cache=True, inline="always")
def _chain(q, dh, model, modified, frames, x_out, jac_out, with_jacobian):
    # One configuration q (n,).  dh[i] = (theta_i, d_i, prismatic_i); model[i] =
    # (left_i, right_i, axis_i) for i < n and model[n] = (base, effector, unused).
    # Link i is left_i rotz(theta_i) transz(d_i) right_i, where modified DH has
    # right = 1 and standard DH left = 1 (so that product is skipped); joint i
    # acts about axis_i in the frame z_i = base x_1 ... x_{i-1} left_i, and
    # column i of the Jacobian is 0.5 z_i axis_i z_i* x (DQ Robotics'
    # pose_jacobian, written as an adjoint).  The running pose is kept in eight
    # scalars, not an array: each product then waits on registers instead of a
    # store and a load (pose 0.24 -> 0.13 us for 6 joints).
    n = q.shape[0]
    b = model[n, 0]
    p0, p1, p2, p3, p4, p5, p6, p7 = b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]
    for i in range(n):
        qi = q[i]
        th = dh[i, 0]
        dd = dh[i, 1]
        if dh[i, 2] != 0.0:
            dd += qi
        else:
            th += qi
        c = math.cos(0.5 * th)
        s = math.sin(0.5 * th)
        fr = frames[i]
        if modified:
            m = model[i, 0]
            f0, f1, f2, f3, f4, f5, f6, f7 = _dq_mul_s(p0, p1, p2, p3, p4, p5, p6, p7,
                                                      m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7])
            fr[0], fr[1], fr[2], fr[3], fr[4], fr[5], fr[6], fr[7] = f0, f1, f2, f3, f4, f5, f6, f7
            p0, p1, p2, p3, p4, p5, p6, p7 = _z_screw_s(f0, f1, f2, f3, f4, f5, f6, f7, c, s, dd)
        else:
            fr[0], fr[1], fr[2], fr[3], fr[4], fr[5], fr[6], fr[7] = p0, p1, p2, p3, p4, p5, p6, p7
            w0, w1, w2, w3, w4, w5, w6, w7 = _z_screw_s(p0, p1, p2, p3, p4, p5, p6, p7, c, s, dd)
            m = model[i, 1]
            p0, p1, p2, p3, p4, p5, p6, p7 = _dq_mul_s(w0, w1, w2, w3, w4, w5, w6, w7,
                                                      m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7])
    m = model[n, 1]
    (x_out[0], x_out[1], x_out[2], x_out[3], x_out[4], x_out[5], x_out[6],
     x_out[7]) = _dq_mul_s(p0, p1, p2, p3, p4, p5, p6, p7, m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7])
    if with_jacobian:
        x0, x1, x2, x3, x4, x5, x6, x7 = (x_out[0], x_out[1], x_out[2], x_out[3], x_out[4], x_out[5], x_out[6],
                                          x_out[7])
        for i in range(n):
            # the joint's line l = z w z* (w = k, or eps k for a prismatic joint, as model[i, 2] holds):
            # z k z* = r k r* + eps 2 vec(d k r*) for z = r + eps d, both parts pure; then 0.5 l x
            r0, r1, r2, r3 = frames[i, 0], frames[i, 1], frames[i, 2], frames[i, 3]
            n1 = 2.0 * (r1 * r3 + r0 * r2)
            n2 = 2.0 * (r2 * r3 - r0 * r1)
            n3 = r0 * r0 - r1 * r1 - r2 * r2 + r3 * r3
            if dh[i, 2] != 0.0:
                p1, p2, p3, m1, m2, m3 = 0.0, 0.0, 0.0, n1, n2, n3
            else:
                d0, d1, d2, d3 = frames[i, 4], frames[i, 5], frames[i, 6], frames[i, 7]
                # d k = (-d3, d2, -d1, d0); vec((d k) r*) doubled
                _, m1, m2, m3 = _qmul(-d3, d2, -d1, d0, r0, -r1, -r2, -r3)
                p1, p2, p3, m1, m2, m3 = n1, n2, n3, 2.0 * m1, 2.0 * m2, 2.0 * m3
            w, a, b, c = _pure_qmul(p1, p2, p3, x0, x1, x2, x3)
            w1, a1, b1, c1 = _pure_qmul(p1, p2, p3, x4, x5, x6, x7)
            w2, a2, b2, c2 = _pure_qmul(m1, m2, m3, x0, x1, x2, x3)
            jac_out[0, i] = 0.5 * w
            jac_out[1, i] = 0.5 * a
            jac_out[2, i] = 0.5 * b
            jac_out[3, i] = 0.5 * c
            jac_out[4, i] = 0.5 * (w1 + w2)
            jac_out[5, i] = 0.5 * (a1 + a2)
            jac_out[6, i] = 0.5 * (b1 + b2)
            jac_out[7, i] = 0.5 * (c1 + c2)


@njit(cache=True)
def chain_poses(q, dh, model, modified, x_out):
    """Poses ``x_out`` (B, 8) at configurations ``q`` (B, n)."""
    frames = np.empty((q.shape[1], 8))
    unused = np.empty((8, 1))
    for b in range(q.shape[0]):
        _chain(q[b], dh, model, modified, frames, x_out[b], unused, False)


@njit(cache=True)
def chain_poses_jacobians(q, dh, model, modified, x_out, jac_out):
    """Poses ``x_out`` (B, 8) and Jacobians ``jac_out`` (B, 8, n) at configurations ``q`` (B, n)."""
    frames = np.empty((q.shape[1], 8))
    for b in range(q.shape[0]):
        _chain(q[b], dh, model, modified, frames, x_out[b], jac_out[b], True)
