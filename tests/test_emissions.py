"""The thesis appendix's emission functions (`emissions`, `calcemissions`), reproduced independently:
the tables are typed here from the appendix, splines are scipy's B-spline interpolation with MATLAB
`spline`'s not-a-knot ends, linear tables np.interp, lambda clipped to [0.7 + offset, 1.4 - offset]."""

import numpy as np
import pytest
from scipy.interpolate import make_interp_spline

import hybrid_hev as hh
from hybrid_hev.parameters import model_parameters
from hybrid_hev.physics.emissions import catalyst_efficiencies, emission_model, engine_out, species_mass_flows

OFFSET = 0.02
H2 = [(0.67, 6.2e-2), (0.77, 3.3e-2), (0.83, 0.02), (0.91, 8.8e-3), (1.0, 2.2e-3), (1.11, 0), (1.25, 0), (1.4, 0)]
CO = [(0.7, 16), (0.9, 6), (0.96, 3), (1.0, 1.59), (1.1, 0.47), (1.15, 0.45), (1.2, 0.47), (1.3, 0.50), (1.4, 0.48)]
NOX = [(0.7, 0.5), (1.0, 2.8), (1.03, 2.9), (1.1, 2.75), (1.4, 0.94)]
HC = [(0.7, 5), (0.9, 3.18), (1.0, 2.06), (1.1, 1.17), (1.14, 1), (1.2, 1.17), (1.3, 2.2), (1.35, 3.18), (1.4, 5.4)]
O2 = [(0.7, 2.1e-3), (0.77, 2.2e-3), (0.83, 2.67e-3), (0.91, 4.4e-3), (1.0, 6.67e-3), (1.11, 2.67e-2),
      (1.25, 4.8e-2), (1.4, 7e-2)]
CO_EFF = [(0.7, 0.0), (0.89, 0.0), (0.92, 0.03), (0.95, 0.08), (0.97, 0.123), (0.98, 0.36), (0.99, 0.62),
          (1.0, 0.92), (1.003, 0.985), (1.005, 0.995), (1.01, 1.0), (1.025, 1.0), (1.05, 1.0), (1.1, 1.0),
          (1.15, 1.0), (1.4, 1.0)]
NOX_EFF = [(0.7, 1.0), (0.8, 1.0), (0.9, 1.0), (0.97, 1.0), (0.98, 1.0), (0.99, 1.0), (1.0, 0.95), (1.01, 0.2),
           (1.015, 0.8 * np.mean([0.2, 0.043])), (1.02, 0.043), (1.03, 0.029), (1.08, 0.02), (1.15, 0.0),
           (1.2, 0.0), (1.4, 0.0)]
HC_EFF = [(0.7, 0.05), (0.9, 0.18), (0.97, 0.58), (0.98, 0.72), (0.99, 0.84), (1.0, 0.90), (1.01, 0.93),
          (1.02, 0.93), (1.03, 0.93), (1.15, 0.93), (1.4, 0.93)]
M_CO, M_NOX, M_HC, M_TOT = 12 + 16, 14 + 16, 12 + 4, 28.5

LAMBDAS = [0.5, 0.7, 0.72, 0.75, 0.83, 0.9, 0.93, 0.96, 0.975, 0.98, 0.985, 0.99, 0.995, 1.0, 1.002, 1.004,
           1.01, 1.013, 1.02, 1.03, 1.05, 1.1, 1.13, 1.17, 1.25, 1.33, 1.37, 1.38, 1.39, 1.6]


def spline(table, lam):
    x, y = np.array(table, dtype=float).T
    return make_interp_spline(x, y, k=3)(lam)


def linear(table, lam, shift=0.0):
    x, y = np.array(table, dtype=float).T
    return np.interp(lam, x + shift, y)


def appendix_emissions(lam):
    """The appendix's `emissions(lambda)`, written from its listing (lambda a number or an array)."""
    lam = np.clip(lam, 0.7 + OFFSET, 1.4 - OFFSET)
    return {"H2": linear(H2, lam), "CO": spline(CO, lam), "NOx": spline(NOX, lam), "HC": spline(HC, lam),
            "O2": spline(O2, lam), "catEffCO": linear(CO_EFF, lam, -OFFSET),
            "catEffNOx": linear(NOX_EFF, lam, +OFFSET), "catEffHC": linear(HC_EFF, lam, -OFFSET)}


@pytest.fixture(scope="module")
def em():
    return emission_model()


@pytest.mark.parametrize("lam", LAMBDAS)
def test_engine_out_tables_match_the_appendix(em, lam):
    ref = {k: float(v) for k, v in appendix_emissions(lam).items()}
    h2, co, nox, hc, o2 = engine_out(lam, em)
    assert (h2, co, nox, hc, o2) == pytest.approx((ref["H2"], ref["CO"], ref["NOx"], ref["HC"], ref["O2"]),
                                                  abs=1e-9, rel=0)


@pytest.mark.parametrize("lam", LAMBDAS)
def test_catalyst_efficiencies_match_the_appendix(em, lam):
    ref = {k: float(v) for k, v in appendix_emissions(lam).items()}
    assert catalyst_efficiencies(lam, em) == pytest.approx((ref["catEffCO"], ref["catEffNOx"], ref["catEffHC"]),
                                                          abs=1e-9, rel=0)


@pytest.mark.parametrize("lam", [0.8, 0.97, 1.0, 1.01, 1.2])
@pytest.mark.parametrize("lit_off", [False, True])
def test_species_flows_are_calcemissions_per_second(em, lam, lit_off):
    """resultCO = EMF emCO MCO / Mtot / 100, NOx and HC per mille, times (1 - catEff) after light-off."""
    exhaust = 0.015  # air + fuel [kg/s]
    ref = {k: float(v) for k, v in appendix_emissions(lam).items()}
    before = (exhaust * ref["CO"] * M_CO / M_TOT / 100, exhaust * ref["NOx"] * M_NOX / M_TOT / 1000,
              exhaust * ref["HC"] * M_HC / M_TOT / 1000)
    eff = (ref["catEffCO"], ref["catEffNOx"], ref["catEffHC"]) if lit_off else (0.0, 0.0, 0.0)
    after = tuple(b * (1 - e) for b, e in zip(before, eff))
    assert species_mass_flows(lam, exhaust, lit_off, em) == pytest.approx(before + after, abs=1e-15, rel=1e-9)


def test_the_catalyst_cleans_a_stoichiometric_exhaust_and_not_a_rich_one(em):
    """The window the offset sets: near lambda = 1 CO, NOx and HC are converted, rich NOx only."""
    eta_co, eta_nox, eta_hc = catalyst_efficiencies(0.995, em)
    assert eta_co == 1.0 and eta_nox == 1.0 and eta_hc > 0.9
    eta_co, eta_nox, _ = catalyst_efficiencies(0.9, em)
    assert eta_co < 0.1 and eta_nox == 1.0


def test_an_engine_run_down_purges_its_film_through_the_catalyst_at_the_lean_end():
    """The run-down's excess air: the HC efficiency the stop reset uses is the table's leanest (0.93)."""
    p = model_parameters(hh.load_vehicle(), "hybrid")
    assert p.catalyst_run_down_hc_efficiency == HC_EFF[-1][1]


def test_the_not_a_knot_spline_is_scipys_to_rounding():
    """The tables' spline coefficients, computed without scipy, against scipy's CubicSpline on random
    tables of 4 to 30 points; too few points or a non-increasing x are refused."""
    from scipy.interpolate import CubicSpline

    from hybrid_hev.physics.tables import not_a_knot_spline

    rng = np.random.default_rng(3)
    for n in list(range(4, 31)) * 4:
        x = np.cumsum(rng.uniform(0.05, 1.0, n))
        y = rng.normal(size=n)
        expected = CubicSpline(x, y, bc_type="not-a-knot").c.T.ravel()
        assert np.allclose(not_a_knot_spline(x, y), expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    for x, y in (([0.0, 1.0, 2.0], [0.0, 1.0, 0.0]), ([0.0, 2.0, 1.0, 3.0], [0.0, 1.0, 0.0, 1.0])):
        with pytest.raises(ValueError, match="at least 4 points with increasing x"):
            not_a_knot_spline(x, y)
