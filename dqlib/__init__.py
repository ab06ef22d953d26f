"""dqlib: dual quaternions, serial-manipulator kinematics and the H-infinity
kinematic controllers of Figueredo, Adorno, Ishihara and Borges (ICRA 2013).

Layers, each importing only the ones before it::

    algebra -> kinematics -> robots -> control -> simulation -> experiment -> output, plotting, ledger

``import dqlib`` stays light (NumPy, SciPy and the compiled kernels): the submodules with heavier
dependencies -- :mod:`dqlib.ledger` (jsonschema), :mod:`dqlib.symbolic` (SymPy), :mod:`dqlib.plotting` and
:mod:`dqlib.robot_plot` (Matplotlib, imported when drawing) -- are imported on first attribute access
(``dqlib.ledger.record_claims(...)`` works after a bare ``import dqlib``). :mod:`dqlib.output` (where
outputs go, :func:`~dqlib.output.fmt`) and :mod:`dqlib.interop` (DQ Robotics robots as dqlib robots) need
only the standard library and NumPy and are imported with the package.
"""

import importlib as _importlib

from . import _jit_cache

_jit_cache.discard_if_stale()   # before any kernel is loaded from numba's cache

from .algebra import (
    C8,
    C8_DIAG,
    UNIT_TOLERANCE,
    conj,
    from_rotation_translation,
    hamiplus4,
    hamiplus8,
    haminus4,
    haminus8,
    exp,
    is_unit,
    log,
    mul,
    norm,
    normalize,
    quaternion_from_axis_angle,
    random_unit,
    rotation,
    translation,
)

from .kinematics import PRISMATIC, REVOLUTE, SerialManipulator, dh2dq
from .robots import comau_smart_six
from .error import disturbance_gain, error_jacobian, invariant_error, position_error
from .designs import (
    Certificate,
    Design,
    are_gain,
    closed_form_gain,
    closed_form_gain_norm,
    lmi_gain,
    sigma_hat,
    verify_lmi,
)
from .controllers import BaselineController, HInfController
from .simulation import Trajectory, simulate_error_model, simulate_robot
from .metrics import (
    control_effort,
    frequency_response,
    hinf_norm,
    l2_gain,
    match_baseline_gain,
    noise_to_error_ratio,
    noise_to_error_ratios,
)
from .experiment import SectionV, section_v
from . import output
from .output import fmt, output_dir
from . import interop
from .interop import DQRoboticsArm, to_serial_manipulator

__version__ = "0.1.0"

#: Submodules imported on first access (see the module docstring).
_LAZY_SUBMODULES = ("ledger", "symbolic", "plotting", "robot_plot")


def __getattr__(name):
    if name in _LAZY_SUBMODULES:
        return _importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY_SUBMODULES))
