"""Using DQ Robotics robots with dqlib's designs and simulator.

DQ Robotics (``pip install dqrobotics``; not a dependency of dqlib) models an
arm as an object with ``fkm(q)`` returning a ``DQ`` (whose ``vec8()`` is the
paper's ``vec``), ``pose_jacobian(q)`` returning the ``8 x n`` Jacobian, and
``get_dim_configuration_space()``. dqlib's reference simulator
:func:`dqlib.simulate_robot` only needs ``robot.dof`` and
``robot.fkm_and_jacobian(q)`` (for one configuration or a stack of them), and
the designs only need ``x_d``, ``B`` and ``gamma``. Two bridges:

* :class:`DQRoboticsArm` wraps any such object (duck-typed: nothing here
  imports ``dqrobotics``), so a DQ Robotics robot drives dqlib's controllers
  and :func:`~dqlib.simulate_robot` directly;
* :func:`to_serial_manipulator` reads a DQ Robotics DH or MDH robot's table,
  base and effector into a :class:`~dqlib.SerialManipulator` (dqlib's compiled
  kinematics, usable by every dqlib simulator);
* :class:`DQRoboticsStyle` goes the other way: a dqlib robot with DQ Robotics'
  method names, so the adapter can be shown and tested where ``dqrobotics`` is
  not installed.
"""

import numpy as np

from ._validation import as_array
from .kinematics import SerialManipulator

__all__ = ["DQRoboticsArm", "DQRoboticsStyle", "to_serial_manipulator"]


def _vec8(pose):
    return np.asarray(pose.vec8() if hasattr(pose, "vec8") else pose, dtype=float).reshape(8)


class DQRoboticsArm:
    """A DQ Robotics robot seen as a dqlib robot (``dof``, ``fkm``, ``pose_jacobian``, ``fkm_and_jacobian``).

    Parameters
    ----------
    robot : object
        Anything with DQ Robotics' kinematics interface: ``fkm(q)`` (a ``DQ``
        with ``vec8()``, or an array of 8), ``pose_jacobian(q)`` (``8 x n``)
        and ``get_dim_configuration_space()``; e.g.
        ``dqrobotics.robots.KukaLw4Robot.kinematics()``.
    name : str, optional

    Raises
    ------
    TypeError
        If ``robot`` lacks one of the three methods.

    Examples
    --------
    >>> import numpy as np
    >>> import dqlib
    >>> comau = dqlib.comau_smart_six()
    >>> arm = DQRoboticsArm(DQRoboticsStyle(comau))
    >>> q = np.deg2rad([-54.0, 36.0, -90.0, 0.0, 90.0, 0.0])
    >>> bool(np.allclose(arm.fkm(q), comau.fkm(q), rtol=0, atol=1e-15)), arm.dof
    (True, 6)
    """

    def __init__(self, robot, name=None):
        missing = [m for m in ("fkm", "pose_jacobian", "get_dim_configuration_space") if not hasattr(robot, m)]
        if missing:
            raise TypeError(f"robot lacks DQ Robotics' kinematics method(s) {', '.join(missing)}")
        self.robot = robot
        self.dof = int(robot.get_dim_configuration_space())
        self.name = name or type(robot).__name__

    def _configurations(self, q):
        q = as_array(q, "q")
        if q.shape[-1:] != (self.dof,):
            raise ValueError(f"q must have shape (..., {self.dof}) for {self.name}, got shape {q.shape}")
        return q

    def fkm(self, q):
        """End-effector pose ``vec x_m`` of one configuration or a stack of them.

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)

        Returns
        -------
        numpy.ndarray, shape (..., 8)
        """
        q = self._configurations(q)
        flat = q.reshape(-1, self.dof)
        x = np.array([_vec8(self.robot.fkm(np.ascontiguousarray(qi))) for qi in flat])
        return x.reshape(q.shape[:-1] + (8,))

    def pose_jacobian(self, q):
        """The ``8 x n`` pose Jacobian of one configuration or a stack of them.

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)

        Returns
        -------
        numpy.ndarray, shape (..., 8, n)
        """
        q = self._configurations(q)
        flat = q.reshape(-1, self.dof)
        J = np.array([np.asarray(self.robot.pose_jacobian(np.ascontiguousarray(qi)), dtype=float)
                      for qi in flat])
        return J.reshape(q.shape[:-1] + (8, self.dof))

    def fkm_and_jacobian(self, q):
        """Both :meth:`fkm` and :meth:`pose_jacobian` (what :func:`dqlib.simulate_robot` calls).

        Parameters
        ----------
        q : array_like, shape (n,) or (..., n)

        Returns
        -------
        x : numpy.ndarray, shape (..., 8)
        J : numpy.ndarray, shape (..., 8, n)
        """
        return self.fkm(q), self.pose_jacobian(q)


class _Pose:
    """A stand-in for DQ Robotics' ``DQ``: only ``vec8()``."""

    def __init__(self, v):
        self._v = np.asarray(v, dtype=float)

    def vec8(self):
        return self._v.copy()


class DQRoboticsStyle:
    """A dqlib robot with DQ Robotics' method names: ``fkm(q).vec8()``, ``pose_jacobian``, ``get_...``.

    Lets :class:`DQRoboticsArm` and :func:`to_serial_manipulator` be shown and
    tested without ``dqrobotics``; it answers the same calls a
    ``DQ_SerialManipulatorDH``/``MDH`` answers.

    Parameters
    ----------
    robot : SerialManipulator
    """

    def __init__(self, robot):
        if not isinstance(robot, SerialManipulator):
            raise TypeError(f"robot must be a SerialManipulator, got {type(robot).__name__}")
        self._robot = robot

    def fkm(self, q):
        """The pose as an object with ``vec8()``.

        Parameters
        ----------
        q : array_like, shape (n,)

        Returns
        -------
        object with ``vec8()``
        """
        return _Pose(self._robot.fkm(q))

    def pose_jacobian(self, q):
        """The ``8 x n`` pose Jacobian.

        Parameters
        ----------
        q : array_like, shape (n,)

        Returns
        -------
        numpy.ndarray, shape (8, n)
        """
        return self._robot.pose_jacobian(q)

    def get_dim_configuration_space(self):
        """Number of joints."""
        return self._robot.dof

    def get_thetas(self):
        """DH theta offsets."""
        return self._robot.theta.copy()

    def get_ds(self):
        """DH d."""
        return self._robot.d.copy()

    def get_as(self):
        """DH a."""
        return self._robot.a.copy()

    def get_alphas(self):
        """DH alpha."""
        return self._robot.alpha.copy()

    def get_types(self):
        """Joint types (0 revolute, 1 prismatic)."""
        return self._robot.joint_types.astype(float)

    def get_base_frame(self):
        """The base frame, as an object with ``vec8()``."""
        return _Pose(self._robot.base)

    def get_effector(self):
        """The end-effector frame, as an object with ``vec8()``."""
        return _Pose(self._robot.effector)

    @property
    def convention(self):
        """``"standard"`` or ``"modified"`` (DQ Robotics says it by class: ``...DH`` or ``...MDH``)."""
        return self._robot.convention


def to_serial_manipulator(robot, convention=None, name=None):
    """A DQ Robotics DH/MDH robot as a :class:`~dqlib.SerialManipulator`: same table, base and effector.

    Parameters
    ----------
    robot : object
        With ``get_thetas``, ``get_ds``, ``get_as``, ``get_alphas``,
        ``get_types``, ``get_base_frame`` and ``get_effector`` (a
        ``DQ_SerialManipulatorDH`` or ``DQ_SerialManipulatorMDH``).
    convention : {"standard", "modified"}, optional
        Default: ``"modified"`` for a class whose name ends in ``MDH``,
        ``robot.convention`` if it has one, else ``"standard"``.
    name : str, optional

    Returns
    -------
    SerialManipulator

    Raises
    ------
    TypeError
        If ``robot`` lacks the DH accessors.

    Examples
    --------
    >>> import numpy as np
    >>> import dqlib
    >>> comau = dqlib.comau_smart_six()
    >>> copy = to_serial_manipulator(DQRoboticsStyle(comau))
    >>> q = np.linspace(-1.0, 1.0, 6)
    >>> bool(np.allclose(copy.fkm(q), comau.fkm(q), rtol=0, atol=1e-15)), copy.convention
    (True, 'modified')
    """
    getters = ("get_thetas", "get_ds", "get_as", "get_alphas", "get_types", "get_base_frame", "get_effector")
    missing = [g for g in getters if not hasattr(robot, g)]
    if missing:
        raise TypeError(f"robot lacks DQ Robotics' DH accessor(s) {', '.join(missing)}")
    if convention is None:
        if type(robot).__name__.endswith("MDH"):
            convention = "modified"
        else:
            convention = getattr(robot, "convention", "standard")
    table = [np.asarray(getattr(robot, g)(), dtype=float).ravel() for g in getters[:5]]
    return SerialManipulator(np.vstack(table), convention=convention, base=_vec8(robot.get_base_frame()),
                             effector=_vec8(robot.get_effector()), name=name or type(robot).__name__)
