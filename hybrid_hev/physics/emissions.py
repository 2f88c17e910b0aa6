"""Engine-out emissions and catalyst conversion versus lambda: the thesis appendix's functions
``emissions`` (tables, offset, clipping) and ``calcemissions`` (molar masses, exhaust mass flow,
catalyst light-off), compiled.

Tables are in hybrid_hev/data/emissions.toml. Concentrations before the catalyst are not-a-knot cubic
splines of lambda (MATLAB ``spline``); catalyst efficiencies are linear (``interp1``) in lambda, their
lambda columns shifted by the offset (-offset for CO and HC, +offset for NOx). Lambda is clipped to
[0.7 + offset, 1.4 - offset] as the appendix does. The mass flow of a species is

    m_X = m_exh x_X M_X / M_exh,   m_exh = m_air + m_fuel,

with x_X the volume fraction (CO in percent, NOx and HC in per mille) and M_exh = 28.5 g/mol.
After the catalyst it is m_X (1 - eta_X) once the catalyst has lit off, m_X before.
"""

from __future__ import annotations

import functools
import tomllib
from collections import namedtuple
from importlib import resources

import numba as nb
import numpy as np

from .tables import interp_linear_short, interp_piecewise_cubic, not_a_knot_spline

__all__ = ["EmissionModel", "catalyst_efficiencies", "clip_lambda", "emission_model", "engine_out",
           "species_mass_flows"]

_PERCENT = 1e-2
_PER_MILLE = 1e-3


@nb.njit(cache=True, error_model="numpy")
def clip_lambda(lam, em):
    """Lambda held inside the tables' window [lambda_min + offset, lambda_max - offset] [-]."""
    return min(max(lam, em.lambda_min + em.offset), em.lambda_max - em.offset)


@nb.njit(cache=True, error_model="numpy")
def engine_out(lam, em):
    """Before-catalyst (H2 [mole fraction], CO [vol %], NOx [vol per mille], HC [vol per mille],
    O2 [mole fraction]) at lambda, as the appendix's ``emissions`` returns them."""
    lam = clip_lambda(lam, em)
    h2 = interp_linear_short(em.h2_lambda, em.h2_value, lam)
    co = interp_piecewise_cubic(em.co_lambda, em.co_coefficients, lam)
    nox = interp_piecewise_cubic(em.nox_lambda, em.nox_coefficients, lam)
    hc = interp_piecewise_cubic(em.hc_lambda, em.hc_coefficients, lam)
    o2 = interp_piecewise_cubic(em.o2_lambda, em.o2_coefficients, lam)
    return h2, co, nox, hc, o2


@nb.njit(cache=True, error_model="numpy")
def catalyst_efficiencies(lam, em):
    """Catalyst conversion efficiencies (CO, NOx, HC) [-] at lambda."""
    lam = clip_lambda(lam, em)
    return (interp_linear_short(em.catalyst_co_lambda, em.catalyst_co_efficiency, lam),
            interp_linear_short(em.catalyst_nox_lambda, em.catalyst_nox_efficiency, lam),
            interp_linear_short(em.catalyst_hc_lambda, em.catalyst_hc_efficiency, lam))


@nb.njit(cache=True, error_model="numpy", inline="always")
def species_mass_flows(lam, exhaust_flow, lit_off, em):
    """Mass flows [kg/s] of (CO, NOx, HC) before and after the catalyst for the exhaust mass flow
    m_air + m_fuel [kg/s]; the catalyst converts only once ``lit_off``."""
    _, co, nox, hc, _ = engine_out(lam, em)
    scale = exhaust_flow / em.exhaust_molar_mass_g_per_mol
    co_b = scale * co * _PERCENT * em.co_molar_mass_g_per_mol
    nox_b = scale * nox * _PER_MILLE * em.nox_molar_mass_g_per_mol
    hc_b = scale * hc * _PER_MILLE * em.hc_molar_mass_g_per_mol
    if not lit_off:
        return co_b, nox_b, hc_b, co_b, nox_b, hc_b
    eta_co, eta_nox, eta_hc = catalyst_efficiencies(lam, em)
    return co_b, nox_b, hc_b, co_b * (1.0 - eta_co), nox_b * (1.0 - eta_nox), hc_b * (1.0 - eta_hc)


def _rows(table) -> tuple[np.ndarray, np.ndarray]:
    a = np.asarray(table, dtype=np.float64)
    return a[:, 0].copy(), a[:, 1].copy()


def _read_tables() -> dict[str, object]:
    """data/emissions.toml as flat fields: floats and float tuples (spline coefficients interval by
    interval, catalyst lambda columns shifted by the offset)."""
    text = resources.files("hybrid_hev.data").joinpath("emissions.toml").read_text(encoding="utf-8")
    raw = tomllib.loads(text)
    out: dict[str, object] = {k: float(v) for k, v in raw.items() if not isinstance(v, dict)}
    for name, table in raw["before_cat"].items():
        species, kind = name.rsplit("_", 1)
        lam, value = _rows(table)
        out[f"{species}_lambda"] = tuple(lam)
        if kind == "spline":
            out[f"{species}_coefficients"] = not_a_knot_spline(lam, value)
        else:
            out[f"{species}_value"] = tuple(value)
    shift = {"co": -raw["offset"], "nox": raw["offset"], "hc": -raw["offset"]}
    for name, table in raw["catalyst_efficiency"].items():
        species = name.rsplit("_", 1)[0]
        lam, value = _rows(table)
        out[f"catalyst_{species}_lambda"] = tuple(lam + shift[species])
        out[f"catalyst_{species}_efficiency"] = tuple(value)
    return out


_TABLES = _read_tables()
# one class at module level: numba's on-disk cache finds it again by name in a new process
EmissionModel = namedtuple("EmissionModel", sorted(_TABLES))


@functools.cache
def emission_model() -> EmissionModel:
    """The tables of data/emissions.toml, the argument of the compiled functions (read once)."""
    return EmissionModel(**_TABLES)
