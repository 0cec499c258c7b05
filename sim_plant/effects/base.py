"""What every effect declares (model_validation_design.md §2: each effect a named group of physical
parameters with a place where it acts), and how a vessel file's ``effects:`` entry is checked.

An effect module defines one :class:`Effect`: its public name (the vocabulary of vessel files,
the CLI and JSON), the catalogue ids it covers, where it acts, whether it is per thruster, its
parameters (unit, default, physical range) and ``apply``, the model with the effect in it. The
plant then simulates the effect through the fields ``apply`` sets (hull coefficients, the
thrusters' parameters and loss curves, the model's current, the measurement model): it needs no
branch per effect, and a new effect is one module plus its test.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..model import EffectSetting, PlantModel

#: Where an effect acts, in the order of the signal path.
ACTS_ON = ("hull force", "thruster force", "actuator dynamics", "measurement")


@dataclass(frozen=True)
class Parameter:
    """One parameter: the vessel-file key (unit in the name, SI inside), default, physical range
    [low, high], and what it is. Angles are given in degrees in the file (key ``…_deg``) and held
    in radians (``scale`` = π/180)."""

    key: str
    unit: str
    default: float
    low: float
    high: float
    doc: str
    scale: float = 1.0

    def si(self, value: float) -> float:
        return value * self.scale

    @property
    def si_key(self) -> str:
        """The name of the SI value (``…_deg`` → ``…_rad``): what :class:`EffectSetting` holds."""
        return self.key[:-4] + "_rad" if self.key.endswith("_deg") else self.key


DEG = math.pi / 180.0


@dataclass(frozen=True)
class Effect:
    name: str
    catalogue: tuple[str, ...]
    acts_on: str
    per_thruster: bool
    parameters: tuple[Parameter, ...]
    doc: str
    apply: Callable[[PlantModel, EffectSetting], PlantModel]
    #: the parameter a finding reports first (the one "within 20 % of truth" is judged on)
    main: str = ""

    def __post_init__(self) -> None:
        if self.acts_on not in ACTS_ON:
            raise ValueError(f"effect {self.name}: acts_on {self.acts_on!r} is not one of {ACTS_ON}")
        if not self.main:
            object.__setattr__(self, "main", self.parameters[0].key)

    def parameter(self, key: str) -> Parameter:
        for p in self.parameters:
            if p.key == key:
                return p
        raise KeyError(key)

    def setting(self, thruster: str | None = None, **values: float) -> EffectSetting:
        """An :class:`EffectSetting` from file-unit values (defaults for the rest), range-checked."""
        out = []
        for p in self.parameters:
            v = float(values.pop(p.key, p.default))
            if not p.low <= v <= p.high:
                raise ValueError(f"{self.name}.{p.key} = {v:g} {p.unit} is outside its range [{p.low:g}, {p.high:g}]")
            out.append((p.si_key, p.si(v)))
        if values:
            raise ValueError(f"{self.name}: unknown parameters {', '.join(values)}")
        if self.per_thruster and thruster is None:
            raise ValueError(f"{self.name} acts on one thruster: name it")
        if not self.per_thruster and thruster is not None:
            raise ValueError(f"{self.name} is not per thruster (got thruster {thruster})")
        return EffectSetting(self.name, thruster, tuple(out))


def thruster_index(model: PlantModel, setting: EffectSetting) -> int:
    names = model.thrusters.names
    if setting.thruster not in names:
        raise ValueError(f"{setting.name}: no thruster {setting.thruster!r} in the model (have {', '.join(names)})")
    return names.index(setting.thruster)
