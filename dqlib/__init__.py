"""dqlib: dual quaternions, serial-manipulator kinematics and the H-infinity
kinematic controllers of Figueredo, Adorno, Ishihara and Borges (ICRA 2013).

Layers, each importing only the ones before it::

    algebra -> kinematics -> robots -> control -> simulation -> plotting
"""

from .algebra import (
    C8,
    UNIT_TOLERANCE,
    conj,
    from_rotation_translation,
    hamiplus4,
    hamiplus8,
    haminus4,
    haminus8,
    is_unit,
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

__version__ = "0.1.0"
