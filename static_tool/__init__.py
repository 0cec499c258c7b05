"""static_tool: DNV-ST-0111 static DP capability (Levels 1, 2, 2-site) with QP thrust allocation.

Pure Python, standalone (no ROS, no simulator). Typical use::

    from static_tool import load_vessel, builtin_vessel_path, capability, CapabilityOptions
    vessel = load_vessel(builtin_vessel_path("rescue_vessel"))
    result = capability(vessel, CapabilityOptions(level="1", failure="worst"))
    print(result.notation_text)

Frames: body frame x forward, y to port, z up, origin at Lpp/2, centreline, base line.
Environment directions are "from", clockwise from the bow; thrust angles are counter-clockwise
from forward (DNV-ST-0111 §2.8.2, §3.8.2). SI units, power in kW.
"""

from typing import TYPE_CHECKING

from .allocation import AllocationResult, QpAllocator, ThrusterAllocation
from .environment import Site, dp_environment, load_site
from .errors import AllocationError, InputError, StaticToolError
from .loads import Environment, LoadBreakdown, LoadModel
from .regions import ThrustRegion, Zone, build_region, build_regions
from .sweep import (
    CapabilityOptions,
    CapabilityResult,
    CaseResult,
    DirectionResult,
    allocate_demand,
    capability,
    failure_cases,
)
from .vessel import Vessel, builtin_vessel_path, load_vessel, vessel_from_mapping

if TYPE_CHECKING:
    from .reference import ExactAllocator, ReferenceResult


def __getattr__(name: str) -> object:
    """The exact reference allocator on first use: it needs scipy.optimize, which a capability
    run does not (a third of ``import static_tool``, 0.25 s)."""
    if name in ("ExactAllocator", "ReferenceResult"):
        from . import reference

        return getattr(reference, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "AllocationError", "AllocationResult", "CapabilityOptions", "CapabilityResult", "CaseResult",
    "DirectionResult", "Environment", "ExactAllocator", "InputError", "LoadBreakdown", "LoadModel",
    "QpAllocator", "ReferenceResult", "Site", "StaticToolError", "ThrustRegion", "ThrusterAllocation",
    "Vessel", "Zone", "allocate_demand", "build_region", "build_regions", "builtin_vessel_path", "capability",
    "dp_environment", "failure_cases", "load_site", "load_vessel", "vessel_from_mapping",
]
