"""Compiled inner loops of the serial-chain kinematics (numba).

These are the only compiled functions in :mod:`dqlib`.  They take plain float
arrays that :mod:`dqlib.kinematics` has already validated and loop over a
batch of joint configurations with the product written out term by term,
which is what makes a single ``fkm`` + ``pose_jacobian`` call cost a few
microseconds instead of the ~150 us of the equivalent NumPy expression.
The NumPy functions of :mod:`dqlib.algebra` are the reference they are tested
against.
"""

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _qmul(p0, p1, p2, p3, q0, q1, q2, q3):
    # Hamilton product of p = p0 + p1 i + p2 j + p3 k and q.
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0)


@njit(cache=True, inline="always")
def _dq_mul(a, b, out):
    # (aP + eps aD)(bP + eps bD) = aP bP + eps (aP bD + aD bP); out may alias a or b.
    w, x, y, z = _qmul(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3])
    w1, x1, y1, z1 = _qmul(a[0], a[1], a[2], a[3], b[4], b[5], b[6], b[7])
    w2, x2, y2, z2 = _qmul(a[4], a[5], a[6], a[7], b[0], b[1], b[2], b[3])
    out[0], out[1], out[2], out[3] = w, x, y, z
    out[4], out[5], out[6], out[7] = w1 + w2, x1 + x2, y1 + y2, z1 + z2


@njit(cache=True)
def serial_chain(q, theta, d, prismatic, left, right, axes, base, effector, x_out, jac_out, with_jacobian):
    """Forward kinematics (and Jacobian) of a DH chain for a batch ``q`` of shape (B, n).

    Link ``i`` is ``left_i rotz(theta_i) transz(d_i) right_i`` (standard DH has
    ``left = 1``, modified DH ``right = 1``); joint ``i`` acts about ``axes_i``
    in the frame ``z_i = base x_1 ... x_{i-1} left_i``.  Column ``i`` of the
    Jacobian is ``0.5 z_i axes_i z_i* x``.
    """
    n_batch, n = q.shape
    pose = np.empty(8)
    tmp = np.empty(8)
    screw = np.zeros(8)
    frames = np.empty((n, 8))
    conj_frame = np.empty(8)
    for b in range(n_batch):
        pose[:] = base
        for i in range(n):
            th = theta[i]
            dd = d[i]
            if prismatic[i]:
                dd += q[b, i]
            else:
                th += q[b, i]
            c = np.cos(0.5 * th)
            s = np.sin(0.5 * th)
            screw[0] = c
            screw[3] = s
            screw[4] = -0.5 * dd * s
            screw[7] = 0.5 * dd * c
            _dq_mul(pose, left[i], frames[i])
            _dq_mul(frames[i], screw, tmp)
            _dq_mul(tmp, right[i], pose)
        _dq_mul(pose, effector, tmp)
        x_out[b, :] = tmp
        if with_jacobian:
            for i in range(n):
                conj_frame[0] = frames[i, 0]
                conj_frame[4] = frames[i, 4]
                for k in (1, 2, 3, 5, 6, 7):
                    conj_frame[k] = -frames[i, k]
                _dq_mul(frames[i], axes[i], pose)       # z_i w_i
                _dq_mul(conj_frame, x_out[b], screw)  # z_i* x
                _dq_mul(pose, screw, tmp)
                for k in range(8):
                    jac_out[b, k, i] = 0.5 * tmp[k]
            screw[:] = 0.0
