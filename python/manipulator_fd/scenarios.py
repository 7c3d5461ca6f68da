"""The paper's experiments (Section VI) as plant parameter sets."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: Fault onset of the experiments [s]: after the FD's settling time and the smooth start.
T_FAULT = 4.0
#: End of each run [s]: three seconds of fault, the last one for the identification error.
T_END = 7.0

LAWS = {"super_twisting": 1, "suboptimal": 2}


@dataclass(frozen=True)
class Scenario:
    """One coupled run: a plant set-up and the fault code the FD must isolate."""

    name: str
    plant: dict = field(default_factory=dict)
    #: FD fault code of the injected fault (0: none).
    code: int = 0
    kind: str = "none"
    joint: int = 0
    value: float = 0.0
    t_fault: float = T_FAULT
    t_end: float = T_END


def actuator(joint: int, value: float, t_fault: float = T_FAULT, t_end: float = T_END, **extra) -> Scenario:
    return Scenario(
        name=f"actuator {joint} {value:+g} N.m",
        plant={"fault_kind": 1, "fault_joint": joint, "fault_value": value, "fault_time": t_fault, **extra},
        code=joint, kind="actuator", joint=joint, value=value, t_fault=t_fault, t_end=t_end,
    )


def sensor(joint: int, degrees: float, t_fault: float = T_FAULT, t_end: float = T_END, **extra) -> Scenario:
    return Scenario(
        name=f"sensor {joint} {degrees:+g} deg",
        plant={"fault_kind": 2, "fault_joint": joint, "fault_value": math.radians(degrees),
               "fault_time": t_fault, **extra},
        code=3 + joint, kind="sensor", joint=joint, value=math.radians(degrees), t_fault=t_fault, t_end=t_end,
    )


def fault_free(t_end: float = 10.0, **extra) -> Scenario:
    return Scenario(name="fault-free", plant=dict(extra), t_fault=math.inf, t_end=t_end)


#: The paper's six reference experiments (Section VI-C, VI-D), absolute magnitudes as printed.
PAPER = [
    actuator(1, -50.0),
    actuator(2, -20.0),
    actuator(3, -10.0),
    sensor(1, +8.0),
    sensor(2, -12.0),
    sensor(3, +11.0),
]
