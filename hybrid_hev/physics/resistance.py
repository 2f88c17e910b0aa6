"""Longitudinal vehicle dynamics, thesis eq. 2.1: resistance forces on the car."""

import math

import numba as nb

ROLLING_SMOOTHING_MPS = 0.01  # rolling resistance fades in over this speed so that it never pushes backwards


@nb.njit(cache=True, error_model="numpy")
def aerodynamic_force(v, air_density, drag_coefficient, frontal_area):
    """F_a = 1/2 rho c_d A v |v| [N] for speed v [m/s]."""
    return 0.5 * air_density * drag_coefficient * frontal_area * v * abs(v)


@nb.njit(cache=True, error_model="numpy")
def rolling_force(v, mass, gravity, coefficient, road_angle):
    """F_r = c_r m g cos(alpha) [N], smoothed to zero at standstill."""
    return coefficient * mass * gravity * math.cos(road_angle) * math.tanh(v / ROLLING_SMOOTHING_MPS)


@nb.njit(cache=True, error_model="numpy")
def grade_force(mass, gravity, road_angle):
    """F_g = m g sin(alpha) [N]."""
    return mass * gravity * math.sin(road_angle)
