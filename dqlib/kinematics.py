"""Serial-manipulator kinematics with dual quaternions (Section III).

A :class:`SerialManipulator` is built from a Denavit--Hartenberg table, in the
standard or the modified convention, as DQ Robotics' ``DQ_SerialManipulatorDH``
and ``DQ_SerialManipulatorMDH`` are.  Its :meth:`~SerialManipulator.fkm` gives
the end-effector pose ``x_m = x_1^0 x_2^1 ... x_n^{n-1}`` and its
:meth:`~SerialManipulator.pose_jacobian` the 8 x n analytical Jacobian ``J`` of
eq. (2), ``vec(dx_m/dt) = J dtheta/dt``, in closed form.
"""

import numpy as np

from . import algebra
from ._kernels import chain_many, chain_one
from ._validation import as_array, as_unit_dual_quaternion

__all__ = ["REVOLUTE", "PRISMATIC", "dh2dq", "SerialManipulator"]

REVOLUTE = 0
PRISMATIC = 1

_IDENTITY = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
_K = np.array([0.0, 0, 0, 1, 0, 0, 0, 0])          # rotation axis z (revolute)
_EPS_K = np.array([0.0, 0, 0, 0, 0, 0, 0, 1])      # eps k: translation along z (prismatic)
_FLOAT = np.dtype(np.float64)


def _rotx(angle):
    out = np.zeros(np.shape(angle) + (8,))
    out[..., 0] = np.cos(angle / 2)
    out[..., 1] = np.sin(angle / 2)
    return out


def _transx(a):
    out = np.zeros(np.shape(a) + (8,))
    out[..., 0] = 1.0
    out[..., 5] = a / 2
    return out


def _z_screw(theta, d):
    # rotz(theta) transz(d) = c + s k + eps (d/2)(-s + c k), c = cos(theta/2), s = sin(theta/2)
    c, s = np.cos(theta / 2), np.sin(theta / 2)
    out = np.zeros(np.broadcast_shapes(np.shape(theta), np.shape(d)) + (8,))
    out[..., 0] = c
    out[..., 3] = s
    out[..., 4] = -0.5 * d * s
    out[..., 7] = 0.5 * d * c
    return out


def _frame(x, name):
    if x is None:
        return _IDENTITY.copy()
    x = as_unit_dual_quaternion(x, name)
    if x.shape != (8,):
        raise ValueError(f"{name} must be one unit dual quaternion of shape (8,), got shape {x.shape}")
    return x.copy()


def dh2dq(theta, d, a, alpha, convention="standard"):
    """Unit dual quaternion of one Denavit--Hartenberg link.

    Standard: ``rotz(theta) transz(d) transx(a) rotx(alpha)``;
    modified: ``rotx(alpha) transx(a) rotz(theta) transz(d)``.

    Parameters
    ----------
    theta, d, a, alpha : array_like
        DH parameters (radians, metres); they broadcast against each other.
    convention : {"standard", "modified"}

    Returns
    -------
    numpy.ndarray, shape (..., 8)
    """
    theta, d, a, alpha = (as_array(v, name, ndim_min=0) for v, name in
                          ((theta, "theta"), (d, "d"), (a, "a"), (alpha, "alpha")))
    screw = _z_screw(theta, d)
    if convention == "standard":
        return algebra._mul(screw, algebra._mul(_transx(a), _rotx(alpha)))
    if convention == "modified":
        return algebra._mul(algebra._mul(_rotx(alpha), _transx(a)), screw)
    raise ValueError(f"convention must be 'standard' or 'modified', got {convention!r}")


class SerialManipulator:
    """A serial manipulator described by a Denavit--Hartenberg table.

    Parameters
    ----------
    dh : array_like, shape (4, n) or (5, n)
        Rows: theta offsets, d, a, alpha, and optionally the joint types
        (0 revolute, 1 prismatic), as in DQ Robotics' DH matrices.  Radians and
        metres.
    convention : {"standard", "modified"}
        Standard DH (``rotz theta``, ``transz d``, ``transx a``, ``rotx alpha``)
        or modified DH (``rotx alpha``, ``transx a``, ``rotz theta``,
        ``transz d``).
    base, effector : array_like, shape (8,), optional
        Unit dual quaternions of the base frame and the end-effector frame:
        ``fkm = base * prod(links) * effector``.  Identity by default.
    name : str, optional

    Raises
    ------
    ValueError
        On a malformed table, an unknown convention or joint type, or a
        non-unit base or effector.

    Examples
    --------
    >>> import numpy as np
    >>> from dqlib import SerialManipulator
    >>> planar = SerialManipulator([[0, 0], [0, 0], [1.0, 1.0], [0, 0]])
    >>> planar.fkm([0.0, 0.0]).round(12)   # arm stretched along x: p = (2, 0, 0)
    array([1., 0., 0., 0., 0., 1., 0., 0.])
    """

    def __init__(self, dh, convention="standard", base=None, effector=None, name="robot"):
        table = as_array(dh, "dh")
        if table.ndim != 2 or table.shape[0] not in (4, 5) or table.shape[1] < 1:
            raise ValueError(f"dh must have shape (4, n) or (5, n) with n >= 1, got {table.shape}")
        if convention not in ("standard", "modified"):
            raise ValueError(f"convention must be 'standard' or 'modified', got {convention!r}")
        types = table[4] if table.shape[0] == 5 else np.zeros(table.shape[1])
        if not np.all(np.isin(types, (REVOLUTE, PRISMATIC))):
            raise ValueError(f"joint types must be 0 (revolute) or 1 (prismatic), got {types}")
        self.name = name
        self.convention = convention
        self.theta, self.d, self.a, self.alpha = (row.copy() for row in table[:4])
        self.joint_types = types.astype(int)
        self.base = _frame(base, "base")
        self.effector = _frame(effector, "effector")
        self._prismatic = self.joint_types == PRISMATIC
        # Link i = left_i * z screw_i * right_i; one of the two constant sides is the identity.
        identity = np.tile(_IDENTITY, (self.dof, 1))
        if convention == "standard":
            left, right = identity, algebra._mul(_transx(self.a), _rotx(self.alpha))
        else:
            left, right = algebra._mul(_rotx(self.alpha), _transx(self.a)), identity
        axes = np.where(self._prismatic[:, None], _EPS_K, _K)
        # Packed for the compiled kernel (see dqlib._kernels._chain).
        self._dh = np.ascontiguousarray(np.stack([self.theta, self.d, self._prismatic.astype(float)], axis=1))
        self._model = np.zeros((self.dof + 1, 3, 8))
        self._model[:-1, 0], self._model[:-1, 1], self._model[:-1, 2] = left, right, axes
        self._model[-1, 0], self._model[-1, 1] = self.base, self.effector
        self._modified = convention == "modified"
        self._no_jacobian = np.empty((1, 8, self.dof))   # never written: placeholder for fkm

    @property
    def dof(self):
        """Number of joints ``n``."""
        return self.theta.size

    def _evaluate(self, q, with_jacobian):
        n = self.theta.shape[0]
        if (type(q) is np.ndarray and q.dtype == _FLOAT and q.ndim == 1 and q.shape[0] == n
                and q.flags.c_contiguous):
            # Fast path for one configuration: the kernel checks finiteness.
            x = np.empty(8)
            jac = np.empty((8, n)) if with_jacobian else self._no_jacobian[0]
            finite = chain_one(q, self._dh, self._model, self._modified, x, jac, with_jacobian)
        else:
            q = as_array(q, "q", check_finite=False)
            if q.shape[-1] != n:
                raise ValueError(f"q must have shape (..., {n}) for {self.name}, got shape {q.shape}")
            if q.ndim == 1:
                q = np.ascontiguousarray(q)
                x = np.empty(8)
                jac = np.empty((8, n)) if with_jacobian else self._no_jacobian[0]
                finite = chain_one(q, self._dh, self._model, self._modified, x, jac, with_jacobian)
            else:
                batch = q.shape[:-1]
                flat = np.ascontiguousarray(q.reshape(-1, n))
                x = np.empty((flat.shape[0], 8))
                jac = np.empty((flat.shape[0], 8, n)) if with_jacobian else self._no_jacobian
                finite = chain_many(flat, self._dh, self._model, self._modified, x, jac, with_jacobian)
                x = x.reshape(batch + (8,))
                if with_jacobian:
                    jac = jac.reshape(batch + (8, n))
        if not finite:
            raise ValueError("q contains non-finite values (NaN or inf)")
        return (x, jac) if with_jacobian else x

    def fkm(self, q):
        """End-effector pose ``x_m = base x_1^0 ... x_n^{n-1} effector`` (Section III).

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)
            Joint positions (radians for revolute, metres for prismatic joints).

        Returns
        -------
        numpy.ndarray, shape (..., 8)

        Raises
        ------
        ValueError
            If the last axis of ``q`` is not ``n`` or ``q`` is not finite.
        """
        return self._evaluate(q, with_jacobian=False)

    def pose_jacobian(self, q):
        """Analytical Jacobian ``J = d vec(x_m) / d theta`` of eq. (2), in closed form.

        Column ``i`` is ``vec(0.5 Ad(z_i, w_i) x_m)``, where ``z_i`` is the frame
        of joint ``i`` (``base x_1 ... x_{i-1}``, and for modified DH also the
        constant ``rotx(alpha_i) transx(a_i)``) and ``w_i`` the joint's screw
        axis in that frame: ``k`` for a revolute joint, ``eps k`` for a
        prismatic one.

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)

        Returns
        -------
        numpy.ndarray, shape (..., 8, n)
        """
        return self.fkm_and_jacobian(q)[1]

    def fkm_and_jacobian(self, q):
        """Both :meth:`fkm` and :meth:`pose_jacobian` from one pass over the chain.

        Returns
        -------
        x : numpy.ndarray, shape (..., 8)
        J : numpy.ndarray, shape (..., 8, n)
        """
        return self._evaluate(q, with_jacobian=True)
