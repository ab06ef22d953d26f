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
from ._kernels import chain_poses, chain_poses_jacobians
from ._validation import as_array, as_broadcast_shape, as_unit_dual_quaternion

__all__ = ["REVOLUTE", "PRISMATIC", "dh2dq", "SerialManipulator"]

REVOLUTE = 0
PRISMATIC = 1

_IDENTITY = np.array([1.0, 0, 0, 0, 0, 0, 0, 0])
_K = np.array([0.0, 0, 0, 1, 0, 0, 0, 0])          # rotation axis z (revolute)
_EPS_K = np.array([0.0, 0, 0, 0, 0, 0, 0, 1])      # eps k: translation along z (prismatic)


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
    theta : array_like
        Joint angle about ``z`` (radians).
    d : array_like
        Offset along ``z`` (metres).
    a : array_like
        Length along ``x`` (metres).
    alpha : array_like
        Twist about ``x`` (radians).  The four parameters broadcast against
        each other.
    convention : {"standard", "modified"}
        Order of the four elementary motions.

    Returns
    -------
    numpy.ndarray, shape (..., 8)

    Raises
    ------
    ValueError
        On an unknown convention, non-finite parameters, or shapes that do not
        broadcast.
    """
    if convention not in ("standard", "modified"):
        raise ValueError(f"convention must be 'standard' or 'modified', got {convention!r}")
    theta, d, a, alpha = (as_array(v, name, ndim_min=0) for v, name in
                          ((theta, "theta"), (d, "d"), (a, "a"), (alpha, "alpha")))
    shape = as_broadcast_shape([theta, d, a, alpha], ["theta", "d", "a", "alpha"])
    theta, d, a, alpha = (np.broadcast_to(v, shape) for v in (theta, d, a, alpha))
    screw = _z_screw(theta, d)
    if convention == "standard":
        return algebra._mul(screw, algebra._mul(_transx(a), _rotx(alpha)))
    return algebra._mul(algebra._mul(_rotx(alpha), _transx(a)), screw)


def _readonly(array):
    array = np.array(array, dtype=float)
    array.flags.writeable = False
    return array


class SerialManipulator:
    """A serial manipulator described by a Denavit--Hartenberg table.

    A robot is immutable: its attributes are read-only arrays (assigning to
    them or editing them in place raises), and :meth:`with_base` and
    :meth:`with_dh` return modified copies.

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
    base : array_like, shape (8,), optional
        Unit dual quaternion of the base frame.  Identity by default.
    effector : array_like, shape (8,), optional
        Unit dual quaternion of the end-effector frame:
        ``fkm = base * prod(links) * effector``.  Identity by default.
    name : str, optional
        A label used in messages and plots.

    Raises
    ------
    ValueError
        On a malformed table, an unknown convention or joint type, or a
        non-unit base or effector.

    Examples
    --------
    >>> import numpy as np, dqlib
    >>> from dqlib import SerialManipulator
    >>> planar = SerialManipulator([[0, 0], [0, 0], [1.0, 1.0], [0, 0]])
    >>> planar.fkm([0.0, 0.0]).round(12)   # arm stretched along x: p = (2, 0, 0)
    array([1., 0., 0., 0., 0., 1., 0., 0.])
    >>> moved = planar.with_base(dqlib.from_rotation_translation([1.0, 0, 0, 0], [0, 0, 1.0]))
    >>> dqlib.translation(moved.fkm([0.0, 0.0])).round(12)
    array([2., 0., 1.])
    """

    __slots__ = ("_name", "_convention", "_theta", "_d", "_a", "_alpha", "_joint_types", "_base", "_effector",
                 "_dh", "_model", "_modified")

    def __init__(self, dh, convention="standard", base=None, effector=None, name="robot"):
        table = as_array(dh, "dh")
        if table.ndim != 2 or table.shape[0] not in (4, 5) or table.shape[1] < 1:
            raise ValueError(f"dh must have shape (4, n) or (5, n) with n >= 1 joints, got shape {table.shape}")
        if convention not in ("standard", "modified"):
            raise ValueError(f"convention must be 'standard' or 'modified', got {convention!r}")
        if not isinstance(name, str):
            raise TypeError(f"name must be a str, got {type(name).__name__}")
        types = table[4] if table.shape[0] == 5 else np.zeros(table.shape[1])
        if not np.all(np.isin(types, (REVOLUTE, PRISMATIC))):
            raise ValueError(f"joint types (row 5 of dh) must be 0 (revolute) or 1 (prismatic), got {types}")
        set_ = object.__setattr__
        set_(self, "_name", name)
        set_(self, "_convention", convention)
        for attr, row in zip(("_theta", "_d", "_a", "_alpha"), table[:4]):
            set_(self, attr, _readonly(row))
        joint_types = types.astype(int)
        joint_types.flags.writeable = False
        set_(self, "_joint_types", joint_types)
        set_(self, "_base", _readonly(_frame(base, "base")))
        set_(self, "_effector", _readonly(_frame(effector, "effector")))
        prismatic = joint_types == PRISMATIC
        # Link i = left_i * z screw_i * right_i; one of the two constant sides is the identity.
        identity = np.tile(_IDENTITY, (self.dof, 1))
        if convention == "standard":
            left, right = identity, algebra._mul(_transx(self._a), _rotx(self._alpha))
        else:
            left, right = algebra._mul(_rotx(self._alpha), _transx(self._a)), identity
        axes = np.where(prismatic[:, None], _EPS_K, _K)
        # Packed for the compiled kernel (see dqlib._kernels._chain).
        model = np.zeros((self.dof + 1, 3, 8))
        model[:-1, 0], model[:-1, 1], model[:-1, 2] = left, right, axes
        model[-1, 0], model[-1, 1] = self._base, self._effector
        dh_packed = np.ascontiguousarray(np.stack([self._theta, self._d, prismatic.astype(float)], axis=1))
        dh_packed.flags.writeable = False
        model.flags.writeable = False
        set_(self, "_dh", dh_packed)
        set_(self, "_model", model)
        set_(self, "_modified", convention == "modified")

    def __setattr__(self, attr, value):
        raise AttributeError(
            f"SerialManipulator is immutable: cannot set {attr!r}; use robot.with_base(x) or "
            "robot.with_dh(theta=..., d=..., a=..., alpha=...) for a modified copy")

    def __delattr__(self, attr):
        raise AttributeError(f"SerialManipulator is immutable: cannot delete {attr!r}")

    def __repr__(self):
        return f"SerialManipulator(name={self._name!r}, convention={self._convention!r}, dof={self.dof})"

    def __reduce__(self):
        return (SerialManipulator, (self.dh_table, self._convention, self._base, self._effector, self._name))

    # --- read-only attributes ------------------------------------------------------

    @property
    def name(self):
        """The robot's label (str)."""
        return self._name

    @property
    def convention(self):
        """``"standard"`` or ``"modified"`` Denavit--Hartenberg."""
        return self._convention

    @property
    def theta(self):
        """Joint-angle offsets, shape (n,), radians (read-only)."""
        return self._theta

    @property
    def d(self):
        """Offsets along ``z``, shape (n,), metres (read-only)."""
        return self._d

    @property
    def a(self):
        """Link lengths along ``x``, shape (n,), metres (read-only)."""
        return self._a

    @property
    def alpha(self):
        """Link twists about ``x``, shape (n,), radians (read-only)."""
        return self._alpha

    @property
    def joint_types(self):
        """Joint types, shape (n,): 0 revolute, 1 prismatic (read-only)."""
        return self._joint_types

    @property
    def base(self):
        """Base frame, a unit dual quaternion of shape (8,) (read-only)."""
        return self._base

    @property
    def effector(self):
        """End-effector frame, a unit dual quaternion of shape (8,) (read-only)."""
        return self._effector

    @property
    def dof(self):
        """Number of joints ``n``."""
        return self._theta.size

    @property
    def dh_table(self):
        """A new ``(5, n)`` table: theta, d, a, alpha and the joint types (DQ Robotics' layout)."""
        return np.vstack([self._theta, self._d, self._a, self._alpha, self._joint_types.astype(float)])

    # --- modified copies -------------------------------------------------------------

    def with_base(self, base):
        """A copy of this robot on another base frame (same table, joint types and effector).

        Parameters
        ----------
        base : array_like, shape (8,)
            Unit dual quaternion of the new base frame (``None``: identity).

        Returns
        -------
        SerialManipulator
        """
        return SerialManipulator(self.dh_table, self._convention, base, self._effector, self._name)

    def with_effector(self, effector):
        """A copy of this robot with another end-effector frame.

        Parameters
        ----------
        effector : array_like, shape (8,)
            Unit dual quaternion of the new end-effector frame (``None``: identity).

        Returns
        -------
        SerialManipulator
        """
        return SerialManipulator(self.dh_table, self._convention, self._base, effector, self._name)

    def with_dh(self, *, theta=None, d=None, a=None, alpha=None, name=None):
        """A copy with some Denavit--Hartenberg rows replaced (for calibration errors).

        Joint types, convention, base and effector are kept.

        Parameters
        ----------
        theta : array_like, shape (n,), optional
            New joint-angle offsets (radians); unchanged if omitted.
        d : array_like, shape (n,), optional
            New offsets along ``z`` (metres).
        a : array_like, shape (n,), optional
            New link lengths (metres).
        alpha : array_like, shape (n,), optional
            New link twists (radians).
        name : str, optional
            Label of the copy; unchanged if omitted.

        Returns
        -------
        SerialManipulator

        Raises
        ------
        ValueError
            If a row does not have ``n`` finite entries.

        Examples
        --------
        >>> import dqlib
        >>> robot = dqlib.comau_smart_six()
        >>> longer = robot.with_dh(a=robot.a + 0.001)     # 1 mm longer links
        >>> bool(longer.joint_types is not robot.joint_types and (longer.a > robot.a).any())
        True
        """
        table = self.dh_table
        for k, (row, label) in enumerate(((theta, "theta"), (d, "d"), (a, "a"), (alpha, "alpha"))):
            if row is not None:
                row = as_array(row, label, ndim_min=0)
                if row.shape != (self.dof,):
                    raise ValueError(f"{label} must have shape ({self.dof},) for {self._name}, got shape {row.shape}")
                table[k] = row
        return SerialManipulator(table, self._convention, self._base, self._effector,
                                 self._name if name is None else name)

    # --- kinematics ------------------------------------------------------------------

    def _configurations(self, q):
        q = as_array(q, "q")
        n = self._theta.shape[0]
        if q.shape[-1] != n:
            raise ValueError(f"q must have shape (..., {n}) for {self._name}, got shape {q.shape}")
        flat = q.reshape(-1, n)
        return q.shape[:-1], flat if flat.flags.c_contiguous else np.ascontiguousarray(flat)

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
        batch, flat = self._configurations(q)
        x = np.empty((flat.shape[0], 8))
        chain_poses(flat, self._dh, self._model, self._modified, x)
        return x[0] if not batch else x.reshape(batch + (8,))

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
            Joint positions.

        Returns
        -------
        numpy.ndarray, shape (..., 8, n)

        Raises
        ------
        ValueError
            If the last axis of ``q`` is not ``n`` or ``q`` is not finite.
        """
        return self.fkm_and_jacobian(q)[1]

    def fkm_and_jacobian(self, q):
        """Both :meth:`fkm` and :meth:`pose_jacobian` from one pass over the chain.

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)
            Joint positions.

        Returns
        -------
        x : numpy.ndarray, shape (..., 8)
            The pose.
        J : numpy.ndarray, shape (..., 8, n)
            The pose Jacobian.

        Raises
        ------
        ValueError
            If the last axis of ``q`` is not ``n`` or ``q`` is not finite.
        """
        batch, flat = self._configurations(q)
        n = flat.shape[1]
        x = np.empty((flat.shape[0], 8))
        jac = np.empty((flat.shape[0], 8, n))
        chain_poses_jacobians(flat, self._dh, self._model, self._modified, x, jac)
        if not batch:
            return x[0], jac[0]
        return x.reshape(batch + (8,)), jac.reshape(batch + (8, n))
