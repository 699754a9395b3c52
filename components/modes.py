"""Operating modes exchanged between the controller and the tether (integer enum signal).

The controller (supervisory loop) picks the mode and its set points each macro step; the
tether's operating-point solver (the regulator's fast inner loop: maximum-power tracking,
power clipping, contactor gas-feed ramp) finds the electrical operating point that meets
them.  See docs/design.md, "Control split".
"""

from enum import IntEnum


class Mode(IntEnum):
    IDLE = 0  #: open circuit, I = 0
    GENERATOR_MAX_POWER = 1  #: eq 140-141: maximise the load power
    GENERATOR_LIMITED = 2  #: §14.2: clip to power_upper on the high-efficiency side, ramp I_ia0 below power_lower
    THRUSTER_CURRENT = 3  #: eq 4d at constant current (setpoint in A)
    THRUSTER_VOLTAGE = 4  #: eq 4d at constant supply voltage (setpoint in V)
    THRUSTER_POWER = 5  #: eq 4d at constant supply power (setpoint in W)
    THRUSTER_THRUST = 6  #: eq 4d at constant thrust magnitude (setpoint in N, FLAG K4)
    BARE_THRUSTER = 7  #: §5.4: partly insulated bare thruster at φ_A = 0, thrust cap by 100 m shortening
    GENERATOR_FIXED_LOAD = 8  #: eq 4a with a fixed load resistance R_L (load_resistance_cmd in Ω), no power tracking


GENERATOR_MODES = frozenset({Mode.GENERATOR_MAX_POWER, Mode.GENERATOR_LIMITED, Mode.GENERATOR_FIXED_LOAD})
THRUSTER_MODES = frozenset(
    {Mode.THRUSTER_CURRENT, Mode.THRUSTER_VOLTAGE, Mode.THRUSTER_POWER, Mode.THRUSTER_THRUST, Mode.BARE_THRUSTER}
)
