"""Physical effects as terms of the plant model (issue 13; model_validation_design.md §2).

Every module of this package but :mod:`.base` defines ``EFFECT``, one :class:`~.base.Effect`;
:data:`REGISTRY` finds them all, so that adding an effect is adding its module (and its test).
:func:`apply_effects` gives the model with a list of settings applied in order; a vessel file's
``effects:`` section (read by :mod:`sim_plant.config`) is such a list.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Iterable

from ..model import EffectSetting, PlantModel
from .base import Effect


def _discover() -> dict[str, Effect]:
    out: dict[str, Effect] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name == "base":
            continue
        effect = importlib.import_module(f"{__name__}.{info.name}").EFFECT
        if effect.name != info.name:
            raise RuntimeError(f"sim_plant.effects.{info.name} defines effect {effect.name!r}: name the module after it")
        out[effect.name] = effect
    return out


REGISTRY: dict[str, Effect] = _discover()


def apply_effects(model: PlantModel, settings: Iterable[EffectSetting]) -> PlantModel:
    """``model`` with each setting's effect applied, in order (recorded in ``effect_settings``)."""
    import dataclasses

    out = model
    applied = list(model.effect_settings)
    for s in settings:
        if s.name not in REGISTRY:
            raise ValueError(f"no effect named {s.name!r} (have {', '.join(REGISTRY)})")
        out = REGISTRY[s.name].apply(out, s)
        applied.append(s)
    return dataclasses.replace(out, effect_settings=tuple(applied))


__all__ = ["REGISTRY", "Effect", "EffectSetting", "apply_effects"]
