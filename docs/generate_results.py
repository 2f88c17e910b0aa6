"""Print our EUDC and FTP-75 results next to the thesis's chapter 3 tables (Markdown):
python docs/generate_results.py"""

import hybrid_hev as hh
from hybrid_hev.comparison import thesis_results


def main() -> None:
    print("| cycle | strategy | clutch closed [%] (thesis) | couplings (thesis) | clutch energy [J] (thesis) "
          "| fuel [L/100 km] (thesis) | wall time [s] (thesis) | speed RMS / max error [km/h] | SOC end |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    hh.simulate("eudc", strategy="ice")  # compile once, so that wall times are warm
    results = {(cycle, strategy): hh.simulate(cycle, strategy=strategy)
               for cycle, strategies in thesis_results().items() for strategy in strategies}
    for cycle, strategies in thesis_results().items():
        for strategy, ref in strategies.items():
            r = results[cycle, strategy]
            closed = r.clutch_slip_time_pct + r.clutch_locked_time_pct
            print(f"| {cycle} | {strategy} | {closed:.2f} ({ref['clutch_closed_pct']}) "
                  f"| {r.clutch_couplings} ({ref['clutch_couplings']}) "
                  f"| {r.clutch_dissipated_energy_j:.0f} ({ref['clutch_dissipated_energy_j']:.0f}) "
                  f"| {r.fuel_l_per_100km:.2f} ({ref['fuel_l_per_100km']}) "
                  f"| {r.wall_time_s:.3f} ({ref['calculation_time_s']:.0f}) "
                  f"| {r.speed_rmse_kmh:.2f} / {r.speed_max_error_kmh:.2f} | {r.soc_final:.3f} |")
    print()
    print("| cycle | strategy | CO [g/km] (thesis) | HC [g/km] (thesis) | NOx [g/km] (thesis) "
          "| before catalyst CO / HC / NOx [g/km] |")
    print("| --- | --- | --- | --- | --- | --- |")
    for cycle, strategies in thesis_results().items():
        for strategy, ref in strategies.items():
            r = results[cycle, strategy]
            after, before = r.emissions_g_per_km, r.emissions_before_cat_g_per_km
            cells = " | ".join(f"{after[k]:.3f} ({ref[f'{k}_g_per_km']})" for k in ("co", "hc", "nox"))
            print(f"| {cycle} | {strategy} | {cells} "
                  f"| {before['co']:.2f} / {before['hc']:.2f} / {before['nox']:.2f} |")


if __name__ == "__main__":
    main()
