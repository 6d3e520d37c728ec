"""A computed-torque law with a friction compensator, written as a user would (docs/own_law.md)."""
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin


@dataclass
class ComputedTorque:
    """τ = B(q) (q̈_d + Kd ė + Kp e) + C(q, q̇) q̇ + g(q) + f̂(q̇), with Kp = ωn², Kd = 2ζωn and the
    friction compensator f̂ = c_v F_v q̇ + c_c tanh(q̇ / 0.01) (F_v: the URDF's joint damping)."""

    robot: Any
    wn: float = 10.0          # closed-loop natural frequency [rad/s]
    zeta: float = 1.0         # damping ratio
    viscous: float = 1.0      # c_v: × the URDF's viscous friction F_v
    coulomb: float = 0.0      # c_c: Coulomb friction [N m]
    data: Any = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.data = self.robot.model.createData()   # the law's own Pinocchio data

    def reset(self) -> None:
        pass                                         # no internal state

    def __call__(self, t, state, ref):  # noqa: ARG002 (the protocol's t: the law does not read it)
        e, de = ref.q - state.q, ref.v - state.v
        y = ref.a + 2 * self.zeta * self.wn * de + self.wn**2 * e
        tau = pin.rnea(self.robot.model, self.data, state.q, state.v, y)   # B y + C q̇ + g
        return tau + self.viscous * self.robot.damping * state.v + self.coulomb * np.tanh(state.v / 0.01)
