"""Write DQ Robotics' fkm and pose_jacobian on seeded configurations to tests/data/dqrobotics_golden.npz.

Run once, in the benchmark environment (it needs ``dqrobotics``; see requirements-bench.txt)::

    python3.11 -m venv .venv-bench && .venv-bench/bin/pip install -r requirements-bench.txt
    .venv-bench/bin/python tools/make_golden.py

The output is committed; ``tests/test_kinematics.py`` compares dqlib with it at 1e-12 without importing
``dqrobotics`` (as DQ Robotics' own ``DQ_test.m`` writes ``DQ_test.mat`` and ``DQ_test.py`` reads it).
This script does not import dqlib: the arms are built from DQ Robotics' classes and the published tables.

Arms (each stored under its key prefix):

``comau``
    The Comau SMART SiX, modified DH, as DQ Robotics' MATLAB ``robots/ComauSmartSixRobot.m`` (the Python
    binding's ``ComauSmartSixRobot.kinematics()`` raises "not compatible with this version", so the arm is
    built with ``DQ_SerialManipulatorMDH`` from the same table), effector ``i k``.  Configurations: the
    paper's theta_init ``[-54 36 -90 0 90 0]`` deg, the 2013 example's desired ``[90 0 -90 0 90 0]`` deg,
    then seeded uniform ones in ``[-pi, pi]^6``.
``kuka``
    DQ Robotics' ``KukaLw4Robot.kinematics()`` (standard DH, 7 joints), as the binding defines it.
``kuka_framed``
    The same arm with a reference (base) frame and an effector frame set (seeded random unit dual
    quaternions with translations of about 1 m).
``mixed_dh``
    A 5-joint ``DQ_SerialManipulatorDH`` defined here (standard DH) with two prismatic joints, so that
    dqlib's joint-type handling is checked too.

Stored per arm: ``<arm>_dh`` (5 x n: theta, d, a, alpha, type, read back from DQ Robotics), ``<arm>_base``,
``<arm>_effector`` (vec8), ``<arm>_q`` (N x n), ``<arm>_fkm`` (N x 8), ``<arm>_jacobian`` (N x 8 x n);
``meta`` is a JSON string with the versions, the seed and the convention of each arm.
"""

import argparse
import datetime
import json
import platform
from importlib import metadata
from pathlib import Path

import numpy as np
import dqrobotics
from dqrobotics.robot_modeling import DQ_SerialManipulatorDH, DQ_SerialManipulatorMDH
from dqrobotics.robots import KukaLw4Robot

ROOT = Path(__file__).resolve().parent.parent
OUTPUT = ROOT / "tests" / "data" / "dqrobotics_golden.npz"
SEED = 20130506
N_RANDOM = 20
PI = np.pi

# DQ Robotics' MATLAB robots/ComauSmartSixRobot.m (modified DH, metres, radians); row 5: joint types.
COMAU_MDH = np.array([
    [0, -PI / 2, PI / 2, 0, 0, 0],
    [-0.45, 0, 0, -0.64707, 0, -0.095],
    [0, 0.150, 0.590, 0.13, 0, 0],
    [PI, PI / 2, PI, -PI / 2, -PI / 2, PI / 2],
    [0, 0, 0, 0, 0, 0],
])

# A standard-DH arm defined here: revolute, prismatic, revolute, prismatic, revolute.
MIXED_DH = np.array([
    [0.1, -0.3, PI / 2, 0.0, 0.25],
    [0.3, 0.05, 0.0, 0.2, 0.1],
    [0.05, 0.4, 0.35, 0.0, 0.08],
    [PI / 2, 0.0, -PI / 2, PI / 2, 0.0],
    [0, 1, 0, 1, 0],
])


def _random_unit(rng, scale):
    r = rng.standard_normal(4)
    r /= np.linalg.norm(r)
    p = scale * rng.standard_normal(3)
    return dqrobotics.DQ(r) + 0.5 * dqrobotics.E_ * dqrobotics.DQ(np.r_[0.0, p]) * dqrobotics.DQ(r)


def _configurations(rng, types, first=()):
    n = len(types)
    q = rng.uniform(-PI, PI, (N_RANDOM, n))
    q[:, types == 1] = rng.uniform(-0.5, 0.5, (N_RANDOM, int(np.sum(types == 1))))
    return np.vstack([np.asarray(first, float).reshape(-1, n), q]) if len(first) else q


def _table(arm):
    return np.vstack([arm.get_thetas(), arm.get_ds(), arm.get_as(), arm.get_alphas(),
                      np.asarray(arm.get_types(), float)])


def _evaluate(arm, q):
    fkm = np.array([dqrobotics.vec8(arm.fkm(qi)) for qi in q])
    jac = np.array([np.asarray(arm.pose_jacobian(qi)) for qi in q])
    return fkm, jac


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--output", type=Path, default=OUTPUT)
    args = parser.parse_args()
    rng = np.random.default_rng(SEED)

    arms = {}
    comau = DQ_SerialManipulatorMDH(COMAU_MDH)
    comau.set_effector(dqrobotics.i_ * dqrobotics.k_)
    arms["comau"] = (comau, "modified",
                     _configurations(rng, COMAU_MDH[4], np.radians([[-54, 36, -90, 0, 90, 0], [90, 0, -90, 0, 90, 0]])))
    kuka = KukaLw4Robot.kinematics()
    arms["kuka"] = (kuka, "standard", _configurations(rng, np.zeros(7)))
    framed = KukaLw4Robot.kinematics()
    framed.set_reference_frame(_random_unit(rng, 1.0))
    framed.set_effector(_random_unit(rng, 0.2))
    arms["kuka_framed"] = (framed, "standard", _configurations(rng, np.zeros(7)))
    mixed = DQ_SerialManipulatorDH(MIXED_DH)
    arms["mixed_dh"] = (mixed, "standard", _configurations(rng, MIXED_DH[4]))

    data = {}
    for key, (arm, convention, q) in arms.items():
        fkm, jac = _evaluate(arm, q)
        data[f"{key}_dh"] = _table(arm)
        data[f"{key}_base"] = np.asarray(dqrobotics.vec8(arm.get_reference_frame()))
        data[f"{key}_effector"] = np.asarray(dqrobotics.vec8(arm.get_effector()))
        data[f"{key}_q"] = q
        data[f"{key}_fkm"] = fkm
        data[f"{key}_jacobian"] = jac
    meta = {
        "generator": "tools/make_golden.py",
        "dqrobotics": metadata.version("dqrobotics"),
        "numpy": np.__version__,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "date": datetime.date.today().isoformat(),
        "seed": SEED,
        "conventions": {key: convention for key, (_, convention, _) in arms.items()},
        "configurations": {key: len(q) for key, (_, _, q) in arms.items()},
    }
    data["meta"] = np.array(json.dumps(meta, sort_keys=True))
    args.output.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(args.output, **data)
    print(f"wrote {args.output}: {json.dumps(meta, sort_keys=True)}")


if __name__ == "__main__":
    main()
