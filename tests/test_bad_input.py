"""Bad-input sweep of dqlib's public API (issue 10, item 6): every bad input gets a ValueError or
TypeError whose message names the argument, at once (no hang, no NaN, no silent non-minimum, no error
from deep inside NumPy, SciPy or numba).

The table is data: one row per case, ``(id, callable, args, kwargs, exception type, substring)``.  The
substring is (part of) the argument's name as the message must give it.  The controllers' and the
simulators' cases are in tests/test_controllers.py and tests/test_closedloop.py.
"""

import math

import numpy as np
import pytest

import dqlib
from dqlib import _validation as V
from dqlib import algebra, designs, error, kinematics, metrics
from dqlib.robots import comau_smart_six

I8 = np.eye(8)[0]
XD = comau_smart_six().fkm(np.radians([90.0, 0, -90, 0, 90, 0]))
BW = error.disturbance_gain(XD, np.ones(8))
ROBOT = comau_smart_six()
PLANAR = kinematics.SerialManipulator([[0, 0], [0, 0], [1.0, 1.0], [0, 0]])
J6 = ROBOT.pose_jacobian(np.zeros(6))
T = np.linspace(0, 1, 11)
E = np.ones((11, 8))
W = np.ones(11)
RAGGED = [[1.0, 2.0], [3.0]]


def _set(obj, attr, value):
    setattr(obj, attr, value)


def _edit_row(row):
    row[0] = 1.0


def _ratio(k):
    return 1.0 / k


CASES = [
    # --- the checkers themselves -------------------------------------------------------------------
    ("as_array None", V.as_array, (None, "foo"), {}, ValueError, "foo"),
    ("as_array str", V.as_array, ("abc", "foo"), {}, ValueError, "foo"),
    ("as_array ragged", V.as_array, (RAGGED, "foo"), {}, ValueError, "foo must be a rectangular"),
    ("as_array nan", V.as_array, ([1.0, np.nan], "foo"), {}, ValueError, "foo contains non-finite"),
    ("as_array complex", V.as_array, (np.ones(2, complex), "foo"), {}, ValueError, "foo must be real"),
    ("as_array last_dim", V.as_array, (np.ones(3), "foo"), {"last_dim": 8}, ValueError, "foo must have shape (..., 8)"),
    ("check_shape ndim", V.check_shape, (np.ones(3), "J", (8, None)), {}, ValueError, "J must have shape (8, n)"),
    ("check_shape size", V.check_shape, (np.ones((7, 2)), "J", (8, None)), {}, ValueError, "J must have shape"),
    ("disturbance matrix rows", V.as_disturbance_matrix, (np.ones(7),), {}, ValueError, "B must have shape (8,)"),
    ("disturbance matrix 3-D", V.as_disturbance_matrix, (np.ones((8, 1, 1)), "Bw"), {}, ValueError, "Bw must have shape"),
    ("disturbance matrix no column", V.as_disturbance_matrix, (np.ones((8, 0)),), {}, ValueError, "B must have shape"),
    ("gain matrix shape", V.as_gain_matrix, (np.eye(7),), {}, ValueError, "K must have shape (8, 8)"),
    ("gain matrix nan", V.as_gain_matrix, (np.full((8, 8), np.nan),), {}, ValueError, "K contains non-finite"),
    ("times decreasing", V.as_times, ([0.0, 2.0, 1.0],), {}, ValueError, "t_eval must be strictly increasing"),
    ("times repeated", V.as_times, ([0.0, 0.0],), {}, ValueError, "t_eval must be strictly increasing"),
    ("times single", V.as_times, ([0.0],), {}, ValueError, "t_eval must be a 1-D array of at least 2"),
    ("times 2-D", V.as_times, (np.ones((2, 2)),), {}, ValueError, "t_eval must be a 1-D"),
    ("times inf", V.as_times, ([0.0, np.inf],), {}, ValueError, "t_eval contains non-finite"),
    ("scalar vector", V.as_positive_scalar, ([1.0, 2.0], "k"), {}, ValueError, "k must be a scalar"),
    ("scalar str", V.as_positive_scalar, ("1", "k"), {}, TypeError, "k must be a real number"),
    ("scalar None", V.as_positive_scalar, (None, "k"), {}, TypeError, "k must be a real number"),
    ("scalar bool", V.as_positive_scalar, (True, "k"), {}, TypeError, "k must be a real number"),
    ("scalar complex", V.as_positive_scalar, (1j, "k"), {}, TypeError, "k must be a real number"),
    ("scalar nan", V.as_positive_scalar, (np.nan, "k"), {}, ValueError, "k must be finite"),
    ("scalar zero", V.as_positive_scalar, (0.0, "k"), {}, ValueError, "k must be > 0"),
    ("unit dq", V.as_unit_dual_quaternion, (2 * I8, "x_d"), {}, ValueError, "x_d must be a unit dual quaternion"),
    ("broadcast", V.as_broadcast_shape, ([np.ones((2, 8)), np.ones((3, 8))], ["a", "b"]), {"core_dims": 1},
     ValueError, "a (2, 8) and b (3, 8)"),
    # --- algebra -------------------------------------------------------------------------------------
    ("conj shape", dqlib.conj, (np.ones(7),), {}, ValueError, "x must have shape (..., 8)"),
    ("conj ragged", dqlib.conj, (RAGGED,), {}, ValueError, "x must be a rectangular"),
    ("conj nan", dqlib.conj, (np.full(8, np.nan),), {}, ValueError, "x contains non-finite"),
    ("mul a shape", dqlib.mul, (np.ones(4), I8), {}, ValueError, "a must have shape"),
    ("mul b nan", dqlib.mul, (I8, np.full(8, np.nan)), {}, ValueError, "b contains non-finite"),
    ("mul a inf batch", dqlib.mul, (np.full((2, 8), np.inf), I8), {}, ValueError, "a contains non-finite"),
    ("mul broadcast", dqlib.mul, (np.ones((2, 8)), np.ones((3, 8))), {}, ValueError, "a (2, 8) and b (3, 8)"),
    ("mul ragged", dqlib.mul, ([[1.0] * 8, [1.0] * 7], I8), {}, ValueError, "a must be a rectangular"),
    ("mul None", dqlib.mul, (None, I8), {}, ValueError, "a must be a numeric array"),
    ("mul complex", dqlib.mul, (I8 * 1j, I8), {}, ValueError, "a must be real"),
    ("norm zero primary", dqlib.norm, (np.zeros(8),), {}, ValueError, "x has a zero primary part"),
    ("norm shape", dqlib.norm, (np.ones(3),), {}, ValueError, "x must have shape"),
    ("hamiplus4 shape", dqlib.hamiplus4, (np.ones(8),), {}, ValueError, "q must have shape (..., 4)"),
    ("haminus4 nan", dqlib.haminus4, ([1.0, 0, 0, np.nan],), {}, ValueError, "q contains non-finite"),
    ("hamiplus8 shape", dqlib.hamiplus8, (np.ones(4),), {}, ValueError, "x must have shape (..., 8)"),
    ("haminus8 str", dqlib.haminus8, ("x",), {}, ValueError, "x must be a numeric array"),
    ("translation non-unit", dqlib.translation, (2 * I8,), {}, ValueError, "x must be a unit dual quaternion"),
    ("translation rounded", dqlib.translation, (np.round(XD, 3),), {}, ValueError, "dqlib.normalize(x)"),
    ("rotation non-unit", dqlib.rotation, (np.ones(8),), {}, ValueError, "x must be a unit dual quaternion"),
    ("is_unit tol nan", dqlib.is_unit, (I8,), {"tol": np.nan}, ValueError, "tol must be finite"),
    ("is_unit tol negative", dqlib.is_unit, (I8,), {"tol": -1.0}, ValueError, "tol must be >= 0"),
    ("is_unit shape", dqlib.is_unit, (np.ones(9),), {}, ValueError, "x must have shape"),
    ("normalize zero primary", dqlib.normalize, (np.r_[np.zeros(4), np.ones(4)],), {}, ValueError,
     "x has a zero primary part"),
    ("normalize inf", dqlib.normalize, (np.full(8, np.inf),), {}, ValueError, "x contains non-finite"),
    ("axis zero", dqlib.quaternion_from_axis_angle, (np.zeros(3), 1.0), {}, ValueError, "axis must be non-zero"),
    ("axis shape", dqlib.quaternion_from_axis_angle, (np.ones(4), 1.0), {}, ValueError, "axis must have shape (..., 3)"),
    ("angle nan", dqlib.quaternion_from_axis_angle, (np.ones(3), np.nan), {}, ValueError, "angle contains non-finite"),
    ("axis/angle broadcast", dqlib.quaternion_from_axis_angle, (np.ones((2, 3)), np.ones(3)), {}, ValueError,
     "axis (leading) (2,) and angle (3,)"),
    ("from_rt non-unit r", dqlib.from_rotation_translation, ([1.0, 1, 0, 0], np.zeros(3)), {}, ValueError,
     "r must be a unit quaternion"),
    ("from_rt p shape", dqlib.from_rotation_translation, ([1.0, 0, 0, 0], np.zeros(4)), {}, ValueError,
     "p must have shape (..., 3)"),
    ("from_rt broadcast", dqlib.from_rotation_translation, (np.tile([1.0, 0, 0, 0], (2, 1)), np.zeros((3, 3))), {},
     ValueError, "r (2, 4) and p (3, 3)"),
    ("log non-unit", dqlib.log, (np.ones(8),), {}, ValueError, "x must be a unit dual quaternion"),
    ("exp not pure", dqlib.exp, (I8,), {}, ValueError, "y must be a pure dual quaternion"),
    ("exp nan", dqlib.exp, (np.full(8, np.nan),), {}, ValueError, "y contains non-finite"),
    ("random_unit scale nan", dqlib.random_unit, (np.random.default_rng(0),), {"translation_scale": np.nan},
     ValueError, "translation_scale must be finite"),
    ("random_unit scale negative", dqlib.random_unit, (np.random.default_rng(0),), {"translation_scale": -1.0},
     ValueError, "translation_scale must be >= 0"),
    ("random_unit scale vector", dqlib.random_unit, (np.random.default_rng(0),), {"translation_scale": [1.0, 2.0]},
     ValueError, "translation_scale must be a scalar"),
    ("random_unit rng seed", dqlib.random_unit, (0,), {}, TypeError, "rng must be a numpy.random.Generator"),
    ("random_unit size", dqlib.random_unit, (np.random.default_rng(0),), {"size": "3"}, TypeError, "size must be"),
    ("random_unit size negative", dqlib.random_unit, (np.random.default_rng(0),), {"size": -2}, ValueError,
     "size must not be negative"),
    # --- kinematics ----------------------------------------------------------------------------------
    ("dh2dq broadcast", dqlib.dh2dq, (np.zeros(2), np.zeros(3), 0.0, 0.0), {}, ValueError, "theta (2,) and d (3,)"),
    ("dh2dq broadcast alpha", dqlib.dh2dq, (0.0, 0.0, np.zeros(2), np.zeros(4)), {}, ValueError, "a (2,) and alpha (4,)"),
    ("dh2dq convention", dqlib.dh2dq, (0, 0, 0, 0, "craig"), {}, ValueError, "convention must be"),
    ("dh2dq nan", dqlib.dh2dq, (np.nan, 0, 0, 0), {}, ValueError, "theta contains non-finite"),
    ("dh2dq ragged", dqlib.dh2dq, (RAGGED, 0, 0, 0), {}, ValueError, "theta must be a rectangular"),
    ("robot dh shape", dqlib.SerialManipulator, (np.zeros((3, 2)),), {}, ValueError, "dh must have shape (4, n)"),
    ("robot dh no joints", dqlib.SerialManipulator, (np.zeros((4, 0)),), {}, ValueError, "dh must have shape"),
    ("robot dh ragged", dqlib.SerialManipulator, ([[0, 0], [0], [1, 1], [0, 0]],), {}, ValueError,
     "dh must be a rectangular"),
    ("robot dh nan", dqlib.SerialManipulator, (np.full((4, 2), np.nan),), {}, ValueError, "dh contains non-finite"),
    ("robot convention", dqlib.SerialManipulator, (np.zeros((4, 2)),), {"convention": "craig"}, ValueError,
     "convention must be"),
    ("robot joint types", dqlib.SerialManipulator, (np.vstack([np.zeros((4, 2)), [0, 2]]),), {}, ValueError,
     "joint types"),
    ("robot base non-unit", dqlib.SerialManipulator, (np.zeros((4, 2)),), {"base": 2 * I8}, ValueError,
     "base must be a unit dual quaternion"),
    ("robot effector stack", dqlib.SerialManipulator, (np.zeros((4, 2)),), {"effector": np.tile(I8, (2, 1))},
     ValueError, "effector must be one unit dual quaternion"),
    ("robot name", dqlib.SerialManipulator, (np.zeros((4, 2)),), {"name": 3}, TypeError, "name must be a str"),
    ("fkm q length", ROBOT.fkm, (np.zeros(5),), {}, ValueError, "q must have shape (..., 6)"),
    ("fkm q nan", ROBOT.fkm, (np.array([0, 0, np.nan, 0, 0, 0]),), {}, ValueError, "q contains non-finite"),
    ("fkm q list nan", ROBOT.fkm, ([0, 0, 0, 0, 0, float("nan")],), {}, ValueError, "q contains non-finite"),
    ("fkm q scalar", ROBOT.fkm, (0.0,), {}, ValueError, "q must have at least 1"),
    ("fkm q ragged", ROBOT.fkm, ([[0.0] * 6, [0.0] * 5],), {}, ValueError, "q must be a rectangular"),
    ("fkm q None", ROBOT.fkm, (None,), {}, ValueError, "q must be a numeric array"),
    ("jacobian q batch shape", ROBOT.pose_jacobian, (np.zeros((3, 7)),), {}, ValueError, "q must have shape (..., 6)"),
    ("fkm_and_jacobian inf", ROBOT.fkm_and_jacobian, (np.full((4, 6), np.inf),), {}, ValueError,
     "q contains non-finite"),
    ("robot set theta", _set, (ROBOT, "theta", np.zeros(6)), {}, AttributeError, "with_dh"),
    ("robot set base", _set, (ROBOT, "base", I8), {}, AttributeError, "with_base"),
    ("robot set new attribute", _set, (ROBOT, "payload", 1.0), {}, AttributeError, "immutable"),
    ("robot edit theta in place", _edit_row, (ROBOT.theta,), {}, ValueError, "read-only"),
    ("robot edit d in place", _edit_row, (ROBOT.d,), {}, ValueError, "read-only"),
    ("robot edit a in place", _edit_row, (ROBOT.a,), {}, ValueError, "read-only"),
    ("robot edit alpha in place", _edit_row, (ROBOT.alpha,), {}, ValueError, "read-only"),
    ("robot edit base in place", _edit_row, (ROBOT.base,), {}, ValueError, "read-only"),
    ("robot edit effector in place", _edit_row, (ROBOT.effector,), {}, ValueError, "read-only"),
    ("with_base non-unit", ROBOT.with_base, (np.ones(8),), {}, ValueError, "base must be a unit dual quaternion"),
    ("with_dh length", ROBOT.with_dh, (), {"a": np.zeros(5)}, ValueError, "a must have shape (6,)"),
    ("with_dh nan", ROBOT.with_dh, (), {"theta": np.full(6, np.nan)}, ValueError, "theta contains non-finite"),
    ("with_dh positional", ROBOT.with_dh, (np.zeros(6),), {}, TypeError, "positional"),
    # --- error ---------------------------------------------------------------------------------------
    ("invariant_error x_d non-unit", dqlib.invariant_error, (I8, np.ones(8)), {}, ValueError, "x_d must be a unit"),
    ("invariant_error x_m shape", dqlib.invariant_error, (np.ones(7), I8), {}, ValueError, "x_m must have shape"),
    ("invariant_error broadcast", dqlib.invariant_error, (np.tile(I8, (2, 1)), np.tile(I8, (3, 1))), {}, ValueError,
     "x_m (2, 8) and x_d (3, 8)"),
    ("invariant_error nan", dqlib.invariant_error, (np.full(8, np.nan), I8), {}, ValueError, "x_m contains non-finite"),
    ("error_jacobian J rows", dqlib.error_jacobian, (I8, np.ones((7, 6))), {}, ValueError, "J must have shape (..., 8, n)"),
    ("error_jacobian J 1-D", dqlib.error_jacobian, (I8, np.ones(8)), {}, ValueError, "J must have at least 2"),
    ("error_jacobian broadcast", dqlib.error_jacobian, (np.tile(I8, (2, 1)), np.ones((3, 8, 6))), {}, ValueError,
     "x_d (2, 8, 1) and J (3, 8, 6)"),
    ("error_jacobian x_d", dqlib.error_jacobian, (np.ones(8), J6), {}, ValueError, "x_d must be a unit"),
    ("disturbance_gain B rows", dqlib.disturbance_gain, (I8, np.ones(7)), {}, ValueError, "B must have shape (8,)"),
    ("disturbance_gain x_d batch", dqlib.disturbance_gain, (np.tile(I8, (2, 1)), np.ones(8)), {}, ValueError,
     "x_d must have shape (8,)"),
    ("disturbance_gain B ragged", dqlib.disturbance_gain, (I8, RAGGED), {}, ValueError, "B must be a rectangular"),
    ("position_error x_m", dqlib.position_error, (np.ones(8), I8), {}, ValueError, "x_m must be a unit"),
    ("position_error broadcast", dqlib.position_error, (np.tile(I8, (2, 1)), np.tile(I8, (3, 1))), {}, ValueError,
     "x_m (2, 8) and x_d (3, 8)"),
    # --- designs -------------------------------------------------------------------------------------
    ("lmi rel_tol 0", dqlib.lmi_gain, (BW, 0.002), {"rel_tol": 0.0}, ValueError, "rel_tol must be > 0"),
    ("lmi rel_tol negative", dqlib.lmi_gain, (BW, 0.002), {"rel_tol": -1.0}, ValueError, "rel_tol must be > 0"),
    ("lmi rel_tol 1e-17", dqlib.lmi_gain, (BW, 0.002), {"rel_tol": 1e-17}, ValueError, "rel_tol must be in [1e-09, 1)"),
    ("lmi rel_tol nan", dqlib.lmi_gain, (BW, 0.002), {"rel_tol": np.nan}, ValueError, "rel_tol must be finite"),
    ("lmi rel_tol 1", dqlib.lmi_gain, (BW, 0.002), {"rel_tol": 1.0}, ValueError, "rel_tol must be in"),
    ("lmi margin 0", dqlib.lmi_gain, (BW, 0.002), {"margin": 0.0}, ValueError, "margin must be > 0"),
    ("lmi margin nan", dqlib.lmi_gain, (BW, 0.002), {"margin": np.nan}, ValueError, "margin must be finite"),
    ("lmi objective", dqlib.lmi_gain, (BW, 0.002), {"objective": "nope"}, ValueError, "objective must be one of"),
    ("lmi old objective", dqlib.lmi_gain, (BW, 0.002), {"objective": "min_gain_norm"}, ValueError,
     "min_eigenvalue_bound"),
    ("lmi solver", dqlib.lmi_gain, (BW, 0.002), {"solver": "NOPE"}, ValueError, "solver must be"),
    ("lmi gamma vector", dqlib.lmi_gain, (BW, [0.002, 0.003]), {}, ValueError, "gamma must be a scalar"),
    ("lmi gamma 0", dqlib.lmi_gain, (BW, 0.0), {}, ValueError, "gamma must be > 0"),
    ("lmi gamma nan", dqlib.lmi_gain, (BW, np.nan), {}, ValueError, "gamma must be finite"),
    ("lmi Bw rows", dqlib.lmi_gain, (np.ones((7, 1)), 0.002), {}, ValueError, "Bw must have shape (8,)"),
    ("lmi Bw zero", dqlib.lmi_gain, (np.zeros(8), 0.002), {}, ValueError, "Bw is zero"),
    ("are c_are 1", dqlib.are_gain, (BW, 0.002, 1.0, np.eye(8)), {}, ValueError, "c_are must be > 1"),
    ("are c_are nan", dqlib.are_gain, (BW, 0.002, np.nan, np.eye(8)), {}, ValueError, "c_are must be finite"),
    ("are c_are vector", dqlib.are_gain, (BW, 0.002, [2.0, 3.0], np.eye(8)), {}, ValueError, "c_are must be a scalar"),
    ("are c_are str", dqlib.are_gain, (BW, 0.002, "2", np.eye(8)), {}, TypeError, "c_are must be a real number"),
    ("are gamma negative", dqlib.are_gain, (BW, -1.0, 2.0, np.eye(8)), {}, ValueError, "gamma must be > 0"),
    ("are M shape", dqlib.are_gain, (BW, 0.002, 2.0, np.eye(7)), {}, ValueError, "M must have shape (8, 8)"),
    ("are M indefinite", dqlib.are_gain, (BW, 0.002, 2.0, np.diag([1.0] * 7 + [-1.0])), {}, ValueError,
     "M must be positive definite"),
    ("are M asymmetric", dqlib.are_gain, (BW, 0.002, 2.0, np.eye(8) + np.triu(np.ones((8, 8)), 1)), {}, ValueError,
     "M must be symmetric"),
    ("are M nan", dqlib.are_gain, (BW, 0.002, 2.0, np.full((8, 8), np.nan)), {}, ValueError, "M contains non-finite"),
    ("closed form alpha 1", dqlib.closed_form_gain, (BW, 0.002, 1.0), {}, ValueError, "alpha must be > 1"),
    ("closed form alpha inf", dqlib.closed_form_gain, (BW, 0.002, np.inf), {}, ValueError, "alpha must be finite"),
    ("closed form alpha vector", dqlib.closed_form_gain, (BW, 0.002, np.array([2.0])), {}, ValueError,
     "alpha must be a scalar"),
    ("closed form gamma None", dqlib.closed_form_gain, (BW, None, 2.0), {}, TypeError, "gamma must be a real number"),
    ("closed form Bw zero", dqlib.closed_form_gain, (np.zeros((8, 1)), 0.002, 2.0), {}, ValueError, "Bw is zero"),
    ("closed form Bw ragged", dqlib.closed_form_gain, (RAGGED, 0.002, 2.0), {}, ValueError, "Bw must be a rectangular"),
    ("sigma_hat gamma vector", dqlib.sigma_hat, (BW, np.ones(2)), {}, ValueError, "gamma must be a scalar"),
    ("closed_form_gain_norm alpha", dqlib.closed_form_gain_norm, (BW, 0.002, 0.5), {}, ValueError, "alpha must be > 1"),
    ("verify_lmi not certificate", designs.verify_lmi, (np.eye(8), np.eye(8), BW, 0.002), {}, ValueError, "LMI (9)"),
    ("verify_lmi P indefinite", designs.verify_lmi, (-np.eye(8), np.eye(8), BW, 0.002), {}, ValueError,
     "P is not positive definite"),
    ("verify_lmi G shape", designs.verify_lmi, (np.eye(8), np.eye(7), BW, 0.002), {}, ValueError, "G must have shape"),
    ("verify_lmi P asymmetric", designs.verify_lmi, (np.triu(np.ones((8, 8))), np.eye(8), BW, 0.002), {}, ValueError,
     "P must be symmetric"),
    ("verify_lmi P zero", designs.verify_lmi, (np.zeros((8, 8)), np.eye(8), BW, 0.002), {}, ValueError, "P is zero"),
    # --- metrics -------------------------------------------------------------------------------------
    ("ratio t decreasing", dqlib.noise_to_error_ratio, (T[::-1], E, W), {}, ValueError, "t must be strictly increasing"),
    ("ratio t 2-D", dqlib.noise_to_error_ratio, (np.ones((11, 1)), E, W), {}, ValueError, "t must be a 1-D"),
    ("ratio e rows", dqlib.noise_to_error_ratio, (T, E[:5], W), {}, ValueError, "e and omega must have"),
    ("ratio omega zero", dqlib.noise_to_error_ratio, (T, E, 0 * W), {}, ValueError, "omega is identically zero"),
    ("ratio omega nan", dqlib.noise_to_error_ratio, (T, E, W * np.nan), {}, ValueError, "omega contains non-finite"),
    ("ratio e 3-D", dqlib.noise_to_error_ratio, (T, np.ones((11, 8, 1)), W), {}, ValueError, "e and omega must have"),
    ("l2 e ragged", dqlib.l2_gain, (T, RAGGED, W), {}, ValueError, "e must be a rectangular"),
    ("l2 t single", dqlib.l2_gain, ([0.0], E[:1], W[:1]), {}, ValueError, "t must be a 1-D array of at least 2"),
    ("hinf K shape", dqlib.hinf_norm, (np.ones((8, 7)), BW), {}, ValueError, "K must have shape"),
    ("hinf K nan", dqlib.hinf_norm, (np.full((8, 8), np.nan), BW), {}, ValueError, "K contains non-finite"),
    ("hinf Bw rows", dqlib.hinf_norm, (np.eye(8), np.ones(7)), {}, ValueError, "Bw must have shape (8,)"),
    ("hinf rtol", dqlib.hinf_norm, (np.eye(8), BW), {"rtol": 0.0}, ValueError, "rtol must be > 0"),
    ("hinf K None", dqlib.hinf_norm, (None, BW), {}, ValueError, "K must be a numeric array"),
    ("freq w nan", dqlib.frequency_response, (np.eye(8), BW, [0.0, np.nan]), {}, ValueError, "w contains non-finite"),
    ("freq singular", dqlib.frequency_response, (np.zeros((8, 8)), BW, [0.0]), {}, ValueError, "singular"),
    ("effort shape", dqlib.control_effort, (np.ones(5),), {}, ValueError, "theta_dot must have shape (n, n)"),
    ("effort nan", dqlib.control_effort, (np.full((3, 6), np.nan),), {}, ValueError, "theta_dot contains non-finite"),
    ("match bracket scalar", dqlib.match_baseline_gain, (0.5, _ratio, 3.0), {}, ValueError, "bracket must be a pair"),
    ("match bracket triple", dqlib.match_baseline_gain, (0.5, _ratio, (1, 2, 3)), {}, ValueError,
     "bracket must be a pair"),
    ("match bracket order", dqlib.match_baseline_gain, (0.5, _ratio, (4.0, 1.0)), {}, ValueError,
     "bracket must satisfy 0 < k_lo < k_hi"),
    ("match bracket nan", dqlib.match_baseline_gain, (0.5, _ratio, (np.nan, 4.0)), {}, ValueError,
     "bracket[0] (k_lo) must be finite"),
    ("match bracket str", dqlib.match_baseline_gain, (0.5, _ratio, ("1", "4")), {}, TypeError, "bracket[0] (k_lo)"),
    ("match bracket negative", dqlib.match_baseline_gain, (0.5, _ratio, (-1.0, 4.0)), {}, ValueError,
     "bracket[0] (k_lo) must be > 0"),
    ("match bracket misses", dqlib.match_baseline_gain, (0.01, _ratio, (1.0, 4.0)), {}, ValueError,
     "does not contain the target"),
    ("match target nan", dqlib.match_baseline_gain, (np.nan, _ratio, (1.0, 4.0)), {}, ValueError,
     "target_ratio must be finite"),
    ("match not callable", dqlib.match_baseline_gain, (0.5, 3.0, (1.0, 4.0)), {}, TypeError,
     "simulate_ratio must be a callable"),
    ("match ratio nan", dqlib.match_baseline_gain, (0.5, lambda k: math.nan, (1.0, 4.0)), {}, ValueError,
     "simulate_ratio(1.0) returned nan"),
    ("match ratio None", dqlib.match_baseline_gain, (0.5, lambda k: None, (1.0, 4.0)), {}, ValueError,
     "simulate_ratio(1.0) must return a number"),
    ("match rtol tiny", dqlib.match_baseline_gain, (0.5, _ratio, (1.0, 4.0)), {"rtol": 1e-20}, ValueError,
     "rtol must be at least"),
    ("match xtol nan", dqlib.match_baseline_gain, (0.5, _ratio, (1.0, 4.0)), {"xtol": np.nan}, ValueError,
     "xtol must be finite"),
]


def test_the_table_is_large_enough_and_ids_are_unique():
    ids = [case[0] for case in CASES]
    assert len(ids) == len(set(ids))
    assert len(CASES) >= 100


@pytest.mark.parametrize("case", CASES, ids=[case[0] for case in CASES])
def test_bad_input_is_refused_with_the_argument_named(case):
    _, func, args, kwargs, exc_type, fragment = case
    with pytest.raises(exc_type) as info:
        func(*args, **kwargs)
    assert fragment in str(info.value), f"message {str(info.value)!r} does not contain {fragment!r}"


# --- the good side of the same edges: no overflow to garbage, no wrong refusal -------------------------

def test_normalize_of_a_huge_dual_quaternion():
    x = dqlib.normalize(1e200 * I8)
    np.testing.assert_array_equal(x, I8)
    y = dqlib.normalize(1e-200 * XD)
    assert dqlib.is_unit(y)


def test_axis_angle_with_a_huge_or_tiny_axis_is_unit():
    for scale in (1e200, 1e-200, 1.0):
        r = dqlib.quaternion_from_axis_angle(scale * np.array([1.0, 2.0, 3.0]), 0.7)
        assert abs(np.sum(r * r) - 1.0) <= 4 * np.finfo(float).eps
        np.testing.assert_allclose(r, dqlib.quaternion_from_axis_angle([1.0, 2.0, 3.0], 0.7), rtol=0, atol=1e-15)


def test_exp_of_a_huge_angle_is_a_finite_unit_dual_quaternion():
    y = np.array([0.0, 1e200, 0.0, 0.0, 0.0, 0.1, 0.2, 0.3])
    x = dqlib.exp(y)
    assert np.all(np.isfinite(x)) and dqlib.is_unit(x)
    np.testing.assert_allclose(x[:4], [np.cos(1e200), np.sin(1e200), 0, 0], rtol=0, atol=1e-15)


def test_poses_far_from_the_origin_built_by_dqlib_are_unit():
    rng = np.random.default_rng(5)
    r = dqlib.random_unit(rng, 50)[:, :4]
    for distance in (1e3, 1e7, 1e10):
        p = distance * rng.standard_normal((50, 3))
        x = dqlib.from_rotation_translation(r, p)
        assert np.all(dqlib.is_unit(x))
        np.testing.assert_allclose(dqlib.translation(x), p, rtol=1e-14, atol=0)
        moved = dqlib.mul(x, x[::-1])            # products of such poses stay unit too
        dqlib.translation(moved)
    # ... while a pose rounded to 3 decimals is still refused
    assert not dqlib.is_unit(np.round(XD, 3))


def test_random_unit_translation_scale_zero_is_pure_rotation():
    x = dqlib.random_unit(np.random.default_rng(1), 4, translation_scale=0)
    np.testing.assert_array_equal(x[:, 4:], 0.0)


def test_hinf_norm_of_a_zero_disturbance_is_zero():
    assert dqlib.hinf_norm(np.eye(8), np.zeros(8)) == 0.0


def test_with_base_and_with_dh_return_new_robots_that_keep_joint_types():
    table = np.vstack([ROBOT.dh_table[:4], [0, 1, 0, 0, 1, 0]])
    arm = dqlib.SerialManipulator(table, "modified", effector=ROBOT.effector, name="mixed")
    y = dqlib.from_rotation_translation(dqlib.quaternion_from_axis_angle([0, 0, 1.0], 0.3), [1.0, 2.0, 0.5])
    moved = arm.with_base(y)
    q = np.linspace(-0.5, 0.5, 6)
    np.testing.assert_array_equal(moved.joint_types, arm.joint_types)
    np.testing.assert_allclose(moved.fkm(q), dqlib.mul(y, arm.fkm(q)), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(arm.base, I8)             # the original is unchanged
    longer = arm.with_dh(a=arm.a + 0.01, name="longer")
    np.testing.assert_array_equal(longer.joint_types, arm.joint_types)
    np.testing.assert_array_equal(longer.a, arm.a + 0.01)
    np.testing.assert_array_equal(longer.theta, arm.theta)
    assert longer.name == "longer" and longer.convention == "modified"
    np.testing.assert_array_equal(longer.effector, arm.effector)
    assert not np.allclose(longer.fkm(q), arm.fkm(q))
