"""dqlib: dual quaternions, serial-manipulator kinematics and the H-infinity
kinematic controllers of Figueredo, Adorno, Ishihara and Borges (ICRA 2013).

Layers, each importing only the ones before it::

    algebra -> kinematics -> robots -> control -> simulation -> plotting
"""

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
)
from .experiment import SectionV, section_v

__version__ = "0.1.0"
