"""What a Rerun recording's blueprint shows, read back with rerun's own chunk reader (tests only)."""

from __future__ import annotations

from pathlib import Path

from rerun.chunk import RrdReader


def blueprint_origins(rrd: Path) -> set[str]:
    """The space origins of every view in the recording's (one) blueprint."""
    reader = RrdReader(str(rrd))
    (bp,) = reader.blueprints()
    origins = set()
    for ch in reader.stream(store=bp).to_chunks():
        rb = ch.to_record_batch()
        if "ViewBlueprint:space_origin" in rb.schema.names:
            origins.update(v[0] for v in rb.column("ViewBlueprint:space_origin").to_pylist() if v)
    return origins
