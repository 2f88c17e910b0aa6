"""Mode 2, standstill charging: the ICE drives the EM as a generator through the clutch with the
gearbox in neutral (Figure 2.3), at the charging torque, until SOC reaches soc_high."""

from hybrid_hev.automaton import Mode, Rule
from hybrid_hev.conditions import soc_reached_high, traction
from hybrid_hev.layout import CLUTCH_LOCKED

MODE = Mode(2, "standstill_charging", "Standstill charging", clutch_on=True, throttle="> 0", em_voltage="> 0",
            em=-1, ice=1)

RULES = (
    Rule("electric", (traction,), 10, "launch (always by the EM)"),
    # the EM charges only once the clutch has locked (while it slips, the EM is unloaded)
    Rule("standstill", (soc_reached_high,), 20, "charged to soc_high", clutch_substates=(CLUTCH_LOCKED,)),
)
