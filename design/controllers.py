"""Linear controller structures: P, PI, PI with roll-off, PID with derivative filter,
lead-lag.

A :class:`Controller` acts on the loop error ``e = r_V - y_V`` in LVDT volts and gives a
current deviation [A] about the operating point's current (the EHSA null current). The
tuned gains are positive; ``sign`` (+1 or -1) carries the plant's sign, so that the
applied law is ``i = i_op + sign * C(s) e``. For the EHSA more current retracts the
piston, so its sign is -1. The proportional controller is the paper's LVDT feedback
(eq 70, ``i_e = i - k_b x``): ``k_b`` is ``kp`` times the LVDT gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np

from plants.errors import DesignError

__all__ = ["Controller", "STRUCTURES", "DERIVATIVE_FILTER_RATIO"]

#: gain names of each structure, in the order of the tuning vector
STRUCTURES: dict[str, tuple[str, ...]] = {
    "p": ("kp",),
    "pi": ("kp", "ki"),
    "pi_lowpass": ("kp", "ki", "rolloff"),
    "pid": ("kp", "ki", "kd"),
    "lead_lag": ("k", "zero", "pole"),
}

#: derivative filter: time constant Td/N with N = 10 (Td = kd/kp)
DERIVATIVE_FILTER_RATIO = 10.0


@dataclass(frozen=True)
class Controller:
    """A tuned linear controller.

    Attributes
    ----------
    structure : str
        ``"p"``: ``kp``; ``"pi"``: ``kp + ki/s``; ``"pi_lowpass"``:
        ``(kp + ki/s) / (s/rolloff + 1)`` (a PI whose first-order roll-off keeps the
        loop gain down at the servo's resonances); ``"pid"``:
        ``kp + ki/s + kd s/(Tf s + 1)`` with ``Tf = kd/(N kp)``, N = 10; ``"lead_lag"``:
        ``k (s/zero + 1)/(s/pole + 1)`` (a lead when pole > zero).
    gains : dict
        Positive gains [A/V, A/(V s), A s/V; zero and pole in rad/s].
    sign : int
        +1 or -1: the plant's sign, applied to the output.
    bias : float
        Operating-point current [A] the deviation is added to (for the nonlinear block).
    error_unit : str
        Unit of the error input (``"V"`` for LVDT loops).
    output_name : str
        Name of the output signal.
    """

    structure: str
    gains: dict
    sign: int = 1
    bias: float = 0.0
    error_unit: str = "V"
    output_name: str = "current"
    input_name: str = "error"
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.structure not in STRUCTURES:
            raise DesignError(f"controller structure {self.structure!r}; known: "
                              f"{', '.join(STRUCTURES)}")
        names = STRUCTURES[self.structure]
        if set(self.gains) != set(names):
            raise DesignError(f"{self.structure} controller needs gains {names}, got "
                              f"{tuple(self.gains)}")
        for k, v in self.gains.items():
            if not (math.isfinite(v) and v > 0):
                raise DesignError(f"controller gain {k}={v!r}: must be positive and finite")
        if self.sign not in (1, -1):
            raise DesignError(f"controller sign {self.sign!r}: +1 or -1")

    @classmethod
    def from_vector(cls, structure: str, vector, **kw) -> Controller:
        """Gains from a vector in the order of :data:`STRUCTURES` (the tuning vector)."""
        return cls(structure, dict(zip(STRUCTURES[structure], map(float, vector))), **kw)

    def vector(self) -> np.ndarray:
        return np.array([self.gains[k] for k in STRUCTURES[self.structure]])

    @property
    def has_integrator(self) -> bool:
        return self.structure in ("pi", "pi_lowpass", "pid")

    # ------------------------------------------------------------ transfer functions
    def tf_coefficients(self) -> tuple[list[float], list[float]]:
        """Numerator and denominator of the unsigned ``C(s)`` (highest power first)."""
        g = self.gains
        if self.structure == "p":
            return [g["kp"]], [1.0]
        if self.structure == "pi":
            return [g["kp"], g["ki"]], [1.0, 0.0]
        if self.structure == "pi_lowpass":
            return [g["kp"], g["ki"]], [1.0 / g["rolloff"], 1.0, 0.0]
        if self.structure == "pid":
            tf = g["kd"] / (DERIVATIVE_FILTER_RATIO * g["kp"])
            # kp + ki/s + kd s/(tf s + 1) over s (tf s + 1)
            num = [g["kp"] * tf + g["kd"], g["kp"] + g["ki"] * tf, g["ki"]]
            return num, [tf, 1.0, 0.0]
        k, z, p = g["k"], g["zero"], g["pole"]
        return [k / z, k], [1.0 / p, 1.0]

    def frequency_response(self, s: np.ndarray) -> np.ndarray:
        """Signed ``C(s)`` at complex points ``s`` (vectorized; used by the tuner)."""
        num, den = self.tf_coefficients()
        return self.sign * np.polyval(num, s) / np.polyval(den, s)

    def continuous(self) -> control.StateSpace:
        """Signed controller as a continuous ``StateSpace``: ``error`` -> ``current``."""
        num, den = self.tf_coefficients()
        sys = control.tf([self.sign * c for c in num], den)
        return control.ss(sys, inputs=[self.input_name], outputs=[self.output_name],
                          name="controller")

    def discrete(self, sample_time: float, method: str = "tustin") -> control.StateSpace:
        """Discrete controller by ``control.sample_system`` (``tustin`` or ``zoh``)."""
        sysd = control.sample_system(self.continuous(), sample_time, method=method,
                                     name="controller_discrete")
        return control.ss(sysd.A, sysd.B, sysd.C, sysd.D, sample_time,
                          inputs=[self.input_name], outputs=[self.output_name],
                          name="controller_discrete")

    def describe(self) -> str:
        parts = ", ".join(f"{k}={v:.4g}" for k, v in self.gains.items())
        return f"{self.structure.upper()} ({parts}), sign {self.sign:+d}"

    def to_dict(self) -> dict:
        units = {"kp": f"A/{self.error_unit}", "ki": f"A/({self.error_unit}*s)",
                 "kd": f"A*s/{self.error_unit}", "k": f"A/{self.error_unit}",
                 "zero": "rad/s", "pole": "rad/s", "rolloff": "rad/s"}
        return {"structure": self.structure, "sign": self.sign, "bias_A": self.bias,
                "gains": dict(self.gains),
                "gain_units": {k: units[k] for k in self.gains},
                "derivative_filter_ratio": (DERIVATIVE_FILTER_RATIO
                                            if self.structure == "pid" else None)}
