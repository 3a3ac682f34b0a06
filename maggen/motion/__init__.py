"""maggen.motion: AMASS-format reading and writing, resampling to the IMU rate, procedural motions.

Public API (docs/motion.md): :class:`Motion`, :class:`SmoothMotion`, :func:`load_amass`,
:func:`save_amass`, :func:`resample`, :func:`procedural_motions`, the per-kind generators in
:data:`GENERATORS`, the default rest skeleton and foot model, joint limits.
"""
from .amass import load_amass, save_amass
from .clip import Motion, SmoothMotion
from .resample import resample
from .actions import gestures, jump, lift, reach, sit_stand, squat
from .gaits import jog, turn_in_place, walk
from .library import GENERATORS, KINDS, RATES, procedural_motion, procedural_motions
from .limits import JOINT_LIMITS_DEG, joint_limit_violations
from .skeleton import (DEFAULT_REST_JOINTS, FootGeometry, align_to_floor, default_rest_joints,
                       floor_offset, sole_points)

__all__ = [
    "Motion", "SmoothMotion", "load_amass", "save_amass", "resample", "DEFAULT_REST_JOINTS",
    "FootGeometry", "align_to_floor", "default_rest_joints", "floor_offset", "sole_points",
    "procedural_motions", "procedural_motion", "GENERATORS", "KINDS", "RATES",
    "walk", "jog", "turn_in_place", "gestures", "reach", "lift", "squat", "sit_stand", "jump",
    "JOINT_LIMITS_DEG", "joint_limit_violations",
]
