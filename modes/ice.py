"""Mode 3, ICE: the engine alone drives the car through the clutch (Figure 2.4).

In the hybrid it is used above the ICE-only speed, and like the other engine modes it hands over to
the EM when the input shaft turns too slowly for the engine; in the conventional car it is the driving
mode, braking there is engine drag plus friction brakes, and the clutch keeps the engine above idle.
"""

from hybrid_hev.automaton import Mode, Rule
from hybrid_hev.conditions import (below_ice_only_speed, decelerating, must_decouple, no_traction, soc_low,
                                   soc_reached_high, stopped)

MODE = Mode(3, "ice", "ICE mode", clutch_on=True, throttle="> 0", em_voltage="0", em=0, ice=1)

RULES = (
    Rule("standstill", (stopped, decelerating), 5, "car stopped", strategies=("ice",)),
    Rule("coasting", (no_traction,), 20, "pedals released", strategies=("hybrid",)),
    Rule("electric", (must_decouple,), 25, "input shaft too slow for the ICE", strategies=("hybrid",)),
    Rule("charging", (below_ice_only_speed, soc_low), 30, "below ICE-only speed, SOC low", strategies=("hybrid",)),
    Rule("electric", (below_ice_only_speed, soc_reached_high), 31, "below ICE-only speed, SOC high",
         strategies=("hybrid",)),
    Rule("hybrid", (below_ice_only_speed,), 32, "below ICE-only speed", strategies=("hybrid",)),
)
