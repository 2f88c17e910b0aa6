"""Mode 6, charging: the ICE drives the car and charges the battery through the EM at the constant
charging torque (thesis 2.6.1.1: 20 N m) until SOC reaches soc_high (Figure 2.7)."""

from hybrid_hev.automaton import Mode, Rule
from hybrid_hev.layout import CLUTCH_LOCKED, CLUTCH_SLIPPING
from hybrid_hev.conditions import ice_only_speed, must_decouple, no_traction, soc_above_band

MODE = Mode(6, "charging", "Charging mode", clutch_on=True, throttle="> 0", em_voltage="> 0", em=-1, ice=1)

RULES = (
    Rule("coasting", (no_traction,), 20, "pedals released"),
    Rule("electric", (must_decouple,), 25, "input shaft too slow for the ICE"),
    Rule("ice", (ice_only_speed,), 30, "above ICE-only speed"),
    # SOC rises only while the clutch carries engine torque: with it open the EM carries the whole demand
    Rule("electric", (soc_above_band,), 32, "charged above soc_high",
         clutch_substates=(CLUTCH_SLIPPING, CLUTCH_LOCKED)),
)
