"""Pure-numpy sensor processing of the paper: foot force-torque sensors (SPEC F1-F5) and the
strapdown inertial attitude system (SPEC I1-I9). No MuJoCo here."""

from estimation.attitude import AttitudeConfig, AttitudeEstimate, AttitudeEstimator
from estimation.filters import LowPassBiquad
from estimation.fts import (
    FootSensorProcessor,
    FootWrench,
    FtsCalibration,
    sensor_matrix,
    shift_wrench,
    total_wrench,
)
from estimation.ins import (
    DEFAULT_K_ALPHA,
    GyroBiasEstimator,
    ImuCalibration,
    correct_cross_axis,
    gyro_rates,
    rates_out_of_range,
    specific_force,
)
from estimation.stand import stand_orientation

__all__ = [
    "DEFAULT_K_ALPHA",
    "AttitudeConfig",
    "AttitudeEstimate",
    "AttitudeEstimator",
    "FootSensorProcessor",
    "FootWrench",
    "FtsCalibration",
    "GyroBiasEstimator",
    "ImuCalibration",
    "LowPassBiquad",
    "correct_cross_axis",
    "gyro_rates",
    "rates_out_of_range",
    "sensor_matrix",
    "shift_wrench",
    "specific_force",
    "stand_orientation",
    "total_wrench",
]
