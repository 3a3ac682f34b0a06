"""maggen.imu: raw accelerometer, gyroscope and magnetometer signals of body-worn IMUs.

From a 6-DoF trajectory (``R_GS``, positions) and the total field at the sensors to raw,
sensor-frame measurements with a configurable error model. See docs/imu.md.
"""
from .ideal import (angular_velocity, linear_acceleration, magnetic_field, rotation_increment,
                    specific_force)
from .model import REFERENCE_EARTH_UT, SensorModel
from .sensor_errors import SensorErrors, apply_errors, draw_errors, noise_draws
from .simulate import MIN_FRAMES, RawIMU, simulate, warm_up
from .timing import timestamps

__all__ = [
    "SensorModel", "REFERENCE_EARTH_UT", "RawIMU", "simulate", "MIN_FRAMES", "warm_up",
    "SensorErrors", "draw_errors", "apply_errors", "noise_draws", "timestamps",
    "specific_force", "angular_velocity", "magnetic_field", "linear_acceleration",
    "rotation_increment",
]
