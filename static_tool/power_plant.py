"""The power plant of a vessel file, and the power each thruster can draw in a failure case.

DNV-ST-0111 Level 1 lets power, not only thrust, limit capability (§3.12; reference §8):

- Switchboards joined by **closed** bus-ties form one power group; an open tie separates them.
- A group's available power is its running generators' rated power plus its batteries' power
  (§3.12.2: ``min(0.6·E_BOL / 0.5 h, max discharge)`` when given by energy). Of that,
  ``reserve_fraction`` (10 %, §3.12.3–4) is kept for hotel and other consumers, electrical losses
  included; consumers listed in the file that need more than the reserve take the rest from the
  thrusters: usable = available − max(reserve · available, consumers).
- A prime mover that drives one thruster directly (``direct_drives``) keeps no reserve: that
  thruster draws at most its rated power.
- A thruster draws its DNV power P = P_B·u^1.5 (§8) from the switchboards that feed it; a
  thruster fed from two boards (``{SB1: 0.5, SB2: 0.5}``) has motors of those shares of P_B on
  each, so that losing one board leaves it the other's share.

A failure case may lose thrusters, switchboards and prime movers (failure groups name them). A
lost switchboard takes its generators, batteries and consumers with it, and the other boards of its
group go on (the bus-tie breaker opens). A thruster left with no feed or without its direct
drive is dead (a feed from a group with no usable power left counts as none); one left with
part of its feeds is derated. :func:`power_limits` turns a case into
the limits the allocation takes (:class:`PowerLimits`).

Power in kW at the vessel file's scale in the file; :meth:`PowerPlant.scaled` Froude-scales it.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from .fields import FieldReader

#: §3.12.3–4: share of the generated power kept for hotel and other consumers [-].
DEFAULT_RESERVE_FRACTION = 0.10
#: §3.12.2: a battery counts for 0.6 of its energy at beginning of life over half an hour.
BATTERY_USABLE_ENERGY = 0.6
BATTERY_HOURS = 0.5


@dataclass(frozen=True)
class Generator:
    """A prime mover with its generator on switchboard ``switchboard``, rated ``rated_kw``."""

    name: str
    switchboard: str
    rated_kw: float


@dataclass(frozen=True)
class Battery:
    """Energy storage on ``switchboard``; ``power_kw`` is what it counts for (§3.12.2)."""

    name: str
    switchboard: str
    power_kw: float


@dataclass(frozen=True)
class DirectDrive:
    """A prime mover driving ``thruster`` mechanically, rated ``rated_kw``: no reserve."""

    name: str
    thruster: str
    rated_kw: float


@dataclass(frozen=True)
class Consumer:
    """Another consumer (hotel, cranes, …) on ``switchboard`` drawing ``power_kw``."""

    name: str
    switchboard: str
    power_kw: float


@dataclass(frozen=True)
class PowerPlant:
    """Switchboards, bus-ties, prime movers, batteries, consumers and feeds of one vessel.

    ``feeds`` maps a thruster name to its switchboards and the share of its P_B each feeds (they
    sum to 1); a directly driven thruster has a :class:`DirectDrive` instead.
    """

    switchboards: tuple[str, ...]
    bus_ties: tuple[tuple[str, str, bool], ...]
    generators: tuple[Generator, ...]
    batteries: tuple[Battery, ...]
    direct_drives: tuple[DirectDrive, ...]
    consumers: tuple[Consumer, ...]
    feeds: dict[str, tuple[tuple[str, float], ...]] = field(compare=False)
    reserve_fraction: float = DEFAULT_RESERVE_FRACTION

    @property
    def prime_movers(self) -> tuple[str, ...]:
        """The names of the generators' prime movers and of the direct drives."""
        return tuple(g.name for g in self.generators) + tuple(d.name for d in self.direct_drives)

    def scaled(self, power_scale: float) -> PowerPlant:
        """Every power multiplied by ``power_scale`` (Froude scaling of a model's file)."""
        if power_scale == 1.0:
            return self
        return replace(
            self,
            generators=tuple(replace(g, rated_kw=g.rated_kw * power_scale) for g in self.generators),
            batteries=tuple(replace(b, power_kw=b.power_kw * power_scale) for b in self.batteries),
            direct_drives=tuple(replace(d, rated_kw=d.rated_kw * power_scale) for d in self.direct_drives),
            consumers=tuple(replace(c, power_kw=c.power_kw * power_scale) for c in self.consumers),
        )

    def groups(self, lost: frozenset[str] = frozenset()) -> list[tuple[str, ...]]:
        """The power groups of the switchboards not ``lost``: joined by closed bus-ties, in the
        order of the file (each group's boards in file order)."""
        alive = [s for s in self.switchboards if s not in lost]
        parent = {s: s for s in alive}

        def root(s: str) -> str:
            while parent[s] != s:
                s = parent[s]
            return s

        for a, b, closed in self.bus_ties:
            if closed and a in parent and b in parent:
                parent[root(b)] = root(a)
        out: dict[str, list[str]] = {}
        for s in alive:
            out.setdefault(root(s), []).append(s)
        return [tuple(g) for g in out.values()]


@dataclass(frozen=True)
class PowerLimits:
    """What the allocation of one failure case takes from the power plant (full scale, kW).

    ``feeds`` are (thruster index, group index, largest draw [kW]); ``usable_kw`` per group;
    ``names`` per group (its switchboards joined by "+", or a direct drive's name). Only groups
    that can bind are listed: one whose usable power covers every feed's largest draw is left out.
    """

    feeds: tuple[tuple[int, int, float], ...]
    usable_kw: tuple[float, ...]
    names: tuple[str, ...]

    @property
    def thrusters(self) -> tuple[int, ...]:
        """The thrusters with at least one binding feed, in index order."""
        return tuple(sorted({i for i, _, _ in self.feeds}))


def power_limits(plant: PowerPlant | None, thruster_names: Sequence[str], brake_kw: Sequence[float],
                 lost: frozenset[str] = frozenset()) -> tuple[frozenset[int], PowerLimits | None]:
    """(thrusters dead for want of power, the limits of the rest) with ``lost`` switchboards and
    prime movers out. ``brake_kw`` is each thruster's P_B at the scale of ``plant``."""
    if plant is None:
        return frozenset(), None
    lost_boards = frozenset(s for s in plant.switchboards if s in lost)
    groups = plant.groups(lost_boards)
    group_of = {s: k for k, g in enumerate(groups) for s in g}
    available = [0.0] * len(groups)
    consumers = [0.0] * len(groups)
    for g in plant.generators:
        if g.name not in lost and g.switchboard in group_of:
            available[group_of[g.switchboard]] += g.rated_kw
    for b in plant.batteries:
        if b.name not in lost and b.switchboard in group_of:
            available[group_of[b.switchboard]] += b.power_kw
    for c in plant.consumers:
        if c.switchboard in group_of:
            consumers[group_of[c.switchboard]] += c.power_kw
    usable = [max(a - max(plant.reserve_fraction * a, c), 0.0) for a, c in zip(available, consumers)]
    names = ["+".join(g) for g in groups]
    feeds: list[tuple[int, int, float]] = []
    dead = set()
    drives = {d.thruster: d for d in plant.direct_drives}
    for i, name in enumerate(thruster_names):
        if name in drives:
            d = drives[name]
            if d.name in lost:
                dead.add(i)
                continue
            usable.append(d.rated_kw)
            names.append(d.name)
            feeds.append((i, len(usable) - 1, brake_kw[i]))
            continue
        # a feed from a group with nothing to give is no feed (its thruster may be dead)
        mine = [(group_of[s], share * brake_kw[i]) for s, share in plant.feeds[name]
                if s in group_of and usable[group_of[s]] > 0.0]
        if not mine:
            dead.add(i)
            continue
        by_group: dict[int, float] = {}
        for k, kw in mine:
            by_group[k] = by_group.get(k, 0.0) + kw
        feeds += [(i, k, kw) for k, kw in by_group.items()]
    # a group that covers every draw on it cannot bind, and a feed of a dead thruster draws nothing
    demand = [0.0] * len(usable)
    for _, k, kw in feeds:
        demand[k] += kw
    binding = [k for k in range(len(usable)) if usable[k] < demand[k] * (1.0 - 1e-12)]
    renumber = {k: j for j, k in enumerate(binding)}
    alive_feeds = tuple((i, renumber[k], kw) for i, k, kw in feeds if k in renumber and i not in dead)
    limits = PowerLimits(alive_feeds, tuple(usable[k] for k in binding), tuple(names[k] for k in binding))
    return frozenset(dead), (limits if alive_feeds else None)


# --------------------------------------------------------------------------------------------
# Reading (called by static_tool.vessel, the one reader of vessel files)

_TOP = {"reserve_fraction", "switchboards", "bus_ties", "generators", "batteries", "direct_drives", "consumers",
        "feeds"}


def read_power_plant(r: FieldReader, raw: object, thruster_names: Sequence[str]) -> PowerPlant:
    """The ``power_plant:`` section, every name checked against what it refers to."""
    top = r.mapping(raw, "power_plant")
    r.check_keys(top, "power_plant", _TOP)
    boards = []
    for where, obj in _entries(r, top, "switchboards", {"name", "description"}, required=True):
        name = r.text(obj, "name", where)
        if name in boards:
            raise r.fail(f"{where}.name", name, "duplicate switchboard name")
        boards.append(name)
    if not boards:
        raise r.fail("power_plant.switchboards", [], "a power plant needs at least one switchboard")
    names: set[str] = set()

    def unique(name: str, where: str) -> str:
        if name in names or name in boards:
            raise r.fail(where, name, "duplicate name in the power plant")
        names.add(name)
        return name

    def board(obj: dict[str, Any], where: str) -> str:
        s = r.text(obj, "switchboard", where)
        if s not in boards:
            raise r.fail(f"{where}.switchboard", s, f"no switchboard of that name (have: {', '.join(boards)})")
        return s

    ties = []
    for where, obj in _entries(r, top, "bus_ties", {"between", "closed"}):
        pair = r.items(obj, "between", where, required=True)
        if len(pair) != 2 or pair[0] == pair[1] or not all(p in boards for p in pair):
            raise r.fail(f"{where}.between", pair, f"expected two different switchboards of {', '.join(boards)}")
        ties.append((str(pair[0]), str(pair[1]), r.flag(obj, "closed", where, default=True)))
    gens: list[Generator] = []
    for where, obj in _entries(r, top, "generators", {"name", "switchboard", "rated_kw", "description"}):
        gens.append(Generator(unique(r.text(obj, "name", where), f"{where}.name"), board(obj, where),
                              r.number(obj, "rated_kw", where, positive=True)))
    batteries: list[Battery] = []
    battery_keys = {"name", "switchboard", "power_kw", "energy_kwh", "max_discharge_kw", "description"}
    for where, obj in _entries(r, top, "batteries", battery_keys):
        if ("power_kw" in obj) == ("energy_kwh" in obj or "max_discharge_kw" in obj):
            raise r.fail(where, sorted(k for k in obj if k.endswith(("kw", "kwh"))),
                         "give power_kw, or energy_kwh with max_discharge_kw (DNV-ST-0111 3.12.2)")
        if "power_kw" in obj:
            kw = r.number(obj, "power_kw", where, positive=True)
        else:
            energy = r.number(obj, "energy_kwh", where, positive=True)
            kw = min(BATTERY_USABLE_ENERGY * energy / BATTERY_HOURS, r.number(obj, "max_discharge_kw", where,
                                                                               positive=True))
        batteries.append(Battery(unique(r.text(obj, "name", where), f"{where}.name"), board(obj, where), kw))
    drives: list[DirectDrive] = []
    for where, obj in _entries(r, top, "direct_drives", {"name", "thruster", "rated_kw", "description"}):
        t = r.text(obj, "thruster", where)
        if t not in thruster_names:
            raise r.fail(f"{where}.thruster", t, f"no thruster of that name (have: {', '.join(thruster_names)})")
        if any(d.thruster == t for d in drives):
            raise r.fail(f"{where}.thruster", t, "already has a direct drive")
        drives.append(DirectDrive(unique(r.text(obj, "name", where), f"{where}.name"), t,
                                  r.number(obj, "rated_kw", where, positive=True)))
    consumers: list[Consumer] = []
    for where, obj in _entries(r, top, "consumers", {"name", "switchboard", "power_kw", "description"}):
        consumers.append(Consumer(unique(r.text(obj, "name", where), f"{where}.name"), board(obj, where),
                                  r.number(obj, "power_kw", where, minimum=0.0)))
    feeds = _read_feeds(r, top, boards, thruster_names, {d.thruster for d in drives})
    reserve = r.number(top, "reserve_fraction", "power_plant", default=DEFAULT_RESERVE_FRACTION, minimum=0.0)
    if not reserve < 1.0:
        raise r.fail("power_plant.reserve_fraction", reserve, "must be below 1")
    return PowerPlant(tuple(boards), tuple(ties), tuple(gens), tuple(batteries), tuple(drives), tuple(consumers),
                      feeds, reserve)


def _entries(r: FieldReader, top: dict[str, Any], key: str, allowed: set[str], *,
             required: bool = False) -> Iterator[tuple[str, dict[str, Any]]]:
    """(dotted name, mapping) of each entry of the list ``power_plant.<key>``, its keys checked."""
    for k, item in enumerate(r.items(top, key, "power_plant", required=required)):
        where = f"power_plant.{key}[{k}]"
        obj = r.mapping(item, where)
        r.check_keys(obj, where, allowed)
        yield where, obj


def _read_feeds(r: FieldReader, top: dict[str, Any], boards: Sequence[str], thruster_names: Sequence[str],
                direct: set[str]) -> dict[str, tuple[tuple[str, float], ...]]:
    raw = r.mapping(top.get("feeds", {}), "power_plant.feeds")
    out: dict[str, tuple[tuple[str, float], ...]] = {}
    for t, value in raw.items():
        where = f"power_plant.feeds.{t}"
        if t not in thruster_names:
            raise r.fail(where, value, f"no thruster of that name (have: {', '.join(thruster_names)})")
        if t in direct:
            raise r.fail(where, value, "this thruster has a direct drive; it is not fed from a switchboard")
        shares = {value: 1.0} if isinstance(value, str) else r.mapping(value, where)
        pairs = []
        for s, share in shares.items():
            if s not in boards:
                raise r.fail(f"{where}.{s}", share, f"no switchboard of that name (have: {', '.join(boards)})")
            pairs.append((str(s), r.check_number(share, f"{where}.{s}", positive=True)))
        if not pairs or not math.isclose(sum(p for _, p in pairs), 1.0, rel_tol=0.0, abs_tol=1e-9):
            raise r.fail(where, value, "the shares of P_B a thruster's feeds carry must sum to 1")
        out[str(t)] = tuple(pairs)
    for t in thruster_names:
        if t not in out and t not in direct:
            raise r.fail(f"power_plant.feeds.{t}", "<missing>",
                         "every thruster needs a feed (a switchboard, or {SB1: 0.5, SB2: 0.5}) or a direct drive")
    return out
