"""The summary of a run, computed from the event log, the trace and the final state."""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from .events import ClutchCoupling, EventLog
from .layout import (D_GEAR, X_CO_ENGINE_OUT, X_CO_TAILPIPE, X_DISTANCE, X_E_BAT_LOSS, X_E_BRAKE, X_E_DAMP,
                     X_E_ECH, X_E_EM_LOSS, X_E_GRADE, X_E_ICE, X_E_RESIST, X_E_SLIP, X_FUEL, X_HC_ENGINE_OUT,
                     X_HC_TAILPIPE, X_I_EM, X_NOX_ENGINE_OUT, X_NOX_TAILPIPE, X_PHI_D, X_PHI_P, X_SOC, X_W_E, X_W_EM,
                     X_W_F, X_W_IN, X_W_T, X_W_W)
from .trace import Trace

__all__ = ["LEDGER_SPENT", "LEDGER_SUPPLIED", "Result"]

# the energy ledger (Result.energy_j): what is supplied, and where it goes; fuel_chemical is listed
# beside them (the engine turns part of it into engine_work)
LEDGER_SUPPLIED = ("engine_work", "battery_electrochemical", "starter")
LEDGER_SPENT = ("battery_loss", "machine_copper_loss", "clutch_slip", "clutch_lockup", "synchronizers", "engine_stop",
                "brake_hold", "friction_brakes", "road_resistance", "grade", "viscous_damping", "stored_change")

def stored_energy(p, x: np.ndarray, gear: int) -> float:
    """Kinetic, spring and magnetic energy held in the powertrain and the car [J]."""
    return 0.5 * (p.engine_inertia_kgm2 * x[X_W_E] ** 2
                  + (p.clutch_inertia_kgm2 + p.gearbox_input_inertia_kgm2) * x[X_W_IN] ** 2
                  + p.machine_inertia_kgm2 * x[X_W_EM] ** 2
                  + p.gearbox_output_body_inertias_kgm2[gear] * x[X_W_T] ** 2
                  + p.final_drive_inertia_kgm2 * x[X_W_F] ** 2
                  + p.vehicle_equivalent_inertia_kgm2 * x[X_W_W] ** 2
                  + p.propeller_shaft_stiffness_nm_per_rad * x[X_PHI_P] ** 2
                  + p.drive_shaft_stiffness_nm_per_rad * x[X_PHI_D] ** 2
                  + p.machine_inductance_h * x[X_I_EM] ** 2)


@dataclass
class Result:
    """Outcome of one simulation. ``to_json()`` gives the keys of ``hybrid-hev run --json``."""

    cycle: str
    strategy: str
    backend: str
    duration_s: float
    distance_km: float
    fuel_kg: float
    fuel_l_per_100km: float
    soc_initial: float
    soc_final: float
    soc_min: float
    soc_max: float
    clutch_couplings: int
    clutch_open_time_pct: float
    clutch_slip_time_pct: float
    clutch_locked_time_pct: float
    clutch_dissipated_energy_j: float
    clutch_slip_energy_j: float
    clutch_lockup_loss_j: float
    synchronizer_loss_j: float
    mode_time_s: dict[str, float]
    gear_time_s: dict[str, float]
    transitions: dict[str, int]
    edge_counts: dict[str, int]
    speed_rmse_kmh: float
    speed_max_error_kmh: float
    energy_j: dict[str, float]
    energy_residual_j: float
    energy_residual_pct: float
    wall_time_s: float
    solver: dict[str, float]
    events: EventLog = field(repr=False)
    trace: Trace = field(repr=False)
    couplings: list[ClutchCoupling] = field(repr=False)
    ecms_lambda: float | None = None       # ECMS equivalence factor used (hybrid strategy)
    lambda_calibration_runs: int = 0       # whole-cycle simulations its calibration took
    emissions_g_per_km: dict[str, float] = field(default_factory=dict)             # co, hc, nox after the catalyst
    emissions_before_cat_g_per_km: dict[str, float] = field(default_factory=dict)  # co, hc, nox engine-out
    cold_start: bool = True                # the cycle starts cold: the catalyst converts after its light-off time

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in ("events", "trace", "couplings")}
        out["events"] = len(self.events)
        out["ecms_lambda"] = self.ecms_lambda
        out["lambda_calibration_runs"] = self.lambda_calibration_runs
        out["clutch_coupling_records"] = [c.__dict__ for c in self.couplings]
        return out

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent, default=float)

    @classmethod
    def from_simulation(cls, sim) -> "Result":
        p, x = sim.p, sim.x
        t, xs, ds, qs = sim.rows()
        mode_names = {m.number: m.name for m in sim.automaton.modes.values()}
        trace = Trace(t, xs, ds, qs, sim.p_record, sim.cycle_data, mode_names, sim.options.output_step_s)
        duration = sim.t_end - float(sim.cycle.time_s[0])
        distance_km = x[X_DISTANCE] / 1000.0
        fuel_l = x[X_FUEL] / sim.vehicle.engine.fuel_density_kg_per_m3 * 1000.0
        err = trace["speed_error_kmh"][trace.uniform]
        soc = trace["soc"]
        clutch_time = sim.time_in["clutch"]
        pct = {k: 100.0 * clutch_time.get(k, 0.0) / duration for k in ("open", "slipping", "locked")}
        transitions = Counter(f"{e.source.split('/')[0]}->{e.target.split('/')[0]}"
                              for e in sim.log if e.kind == "mode")
        edges = sim.automaton.edges
        edge_counts = {edges[i].name: n for i, n in sorted(sim.edge_counts.items())}
        losses = dict(sim.losses)

        t_s, w_e, w_in = trace["t_s"], trace["w_e_rad_s"], trace["w_in_rad_s"]

        def peak_slip_between(t0: float, t1: float) -> float:
            rows = slice(np.searchsorted(t_s, t0, side="right"), np.searchsorted(t_s, t1, side="left"))
            slip = w_e[rows] - w_in[rows]  # the rows strictly between t0 and t1 (the trace is in time order)
            return float(np.abs(slip).max()) if slip.size else 0.0

        couplings = sim.log.couplings(peak_slip_between)
        ledger = {
            "fuel_chemical": x[X_FUEL] * p.engine_fuel_lower_heating_value_j_per_kg,
            "engine_work": x[X_E_ICE],
            "engine_losses": x[X_FUEL] * p.engine_fuel_lower_heating_value_j_per_kg - x[X_E_ICE],
            "battery_electrochemical": x[X_E_ECH],
            "starter": -losses.get("starter", 0.0),
            "battery_loss": x[X_E_BAT_LOSS],
            "machine_copper_loss": x[X_E_EM_LOSS],
            "clutch_slip": x[X_E_SLIP],
            "clutch_lockup": losses.get("lockup", 0.0),
            "synchronizers": losses.get("synchronizer", 0.0),
            "engine_stop": losses.get("engine_stop", 0.0),
            "brake_hold": losses.get("brake_hold", 0.0),
            "friction_brakes": x[X_E_BRAKE],
            "road_resistance": x[X_E_RESIST],
            "grade": x[X_E_GRADE],
            "viscous_damping": x[X_E_DAMP],
            "stored_change": stored_energy(p, x, int(sim.d[D_GEAR])) - stored_energy(p, sim.x_initial, 0),
        }
        residual = sum(ledger[k] for k in LEDGER_SUPPLIED) - sum(ledger[k] for k in LEDGER_SPENT)
        gross = sum(abs(ledger[k]) for k in LEDGER_SUPPLIED)
        return cls(
            cycle=sim.cycle.name, strategy=sim.strategy, backend=sim.options.backend, duration_s=duration,
            distance_km=distance_km, fuel_kg=x[X_FUEL],
            fuel_l_per_100km=fuel_l / distance_km * 100.0 if distance_km > 0 else math.nan,
            soc_initial=float(sim.x_initial[X_SOC]), soc_final=float(soc[-1]), soc_min=float(soc.min()),
            soc_max=float(soc.max()), clutch_couplings=len(couplings),
            clutch_open_time_pct=pct["open"], clutch_slip_time_pct=pct["slipping"],
            clutch_locked_time_pct=pct["locked"],
            clutch_dissipated_energy_j=x[X_E_SLIP] + losses.get("lockup", 0.0), clutch_slip_energy_j=x[X_E_SLIP],
            clutch_lockup_loss_j=losses.get("lockup", 0.0), synchronizer_loss_j=losses.get("synchronizer", 0.0),
            mode_time_s=dict(sim.time_in["mode"]), gear_time_s=dict(sim.time_in["gear"]),
            transitions=dict(transitions), edge_counts=edge_counts,
            speed_rmse_kmh=float(np.sqrt(np.mean(err ** 2))), speed_max_error_kmh=float(np.abs(err).max()),
            energy_j={k: float(v) for k, v in ledger.items()}, energy_residual_j=float(residual),
            energy_residual_pct=float(100.0 * residual / gross) if gross > 0 else 0.0,
            wall_time_s=sim.wall_time_s, solver=dict(sim.stats), events=sim.log, trace=trace, couplings=couplings,
            emissions_g_per_km=_per_km(x, (X_CO_TAILPIPE, X_HC_TAILPIPE, X_NOX_TAILPIPE), distance_km),
            emissions_before_cat_g_per_km=_per_km(x, (X_CO_ENGINE_OUT, X_HC_ENGINE_OUT, X_NOX_ENGINE_OUT),
                                                  distance_km),
            cold_start=sim.cycle.cold_start)


def _per_km(x: np.ndarray, indices: tuple[int, int, int], distance_km: float) -> dict[str, float]:
    """Emitted masses [kg] at (CO, HC, NOx) state indices as g/km (appendix calcemissions)."""
    return {name: float(x[i] * 1000.0 / distance_km) if distance_km > 0 else math.nan
            for name, i in zip(("co", "hc", "nox"), indices)}
