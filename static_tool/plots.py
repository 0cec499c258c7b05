"""DNV-style capability polar plots and the one-page PDF report (matplotlib, no display).

Polar convention of DNV-ST-0111 §2.4.2: bow up, angles clockwise, the angle is the direction
the environment comes **from** (90° = from starboard, drawn on the right). Points are joined by
straight lines, which the standard allows for drawing only.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.projections.polar import PolarAxes as Axes  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from . import dnv_tables as T  # noqa: E402
from .sweep import CapabilityResult, CaseResult  # noqa: E402

_FAILURE_COLOURS = ["#e69f00", "#009e73", "#cc79a7", "#56b4e9", "#8c564b", "#7f7f7f", "#bcbd22", "#17becf"]


def _closed(deg: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    order = np.argsort(deg % 360.0)
    th = np.deg2rad(deg[order] % 360.0)
    v = values[order]
    return np.append(th, th[0] + 2 * np.pi), np.append(v, v[0])


def _nice_ticks(vmax: float, n: int = 4) -> list[float]:
    """Round radial tick values up to ``vmax`` (e.g. 10, 20, 30 m/s)."""
    return [float(t) for t in MaxNLocator(n, steps=[1, 2, 2.5, 5, 10]).tick_values(0, vmax) if 0 < t <= vmax]


def _style(ax: Axes, rmax: float, ticks: list[float], label: str) -> None:
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    ax.set_thetagrids(range(0, 360, 30))
    ax.set_rlim(0, rmax)
    ax.set_rticks(ticks)
    # radial labels between two spokes, on a white patch so that curves do not hide them
    ax.set_rlabel_position(195)
    for t in ax.get_yticklabels():
        t.set_bbox({"facecolor": "white", "edgecolor": "none", "alpha": 0.8, "pad": 0.5})
    ax.tick_params(labelsize=7)
    ax.set_title(label, fontsize=9, pad=12)
    # a small bow-up hull silhouette at the centre, under the curves
    hull = np.array([(0, 1.0), (0.3, 0.45), (0.3, -0.9), (-0.3, -0.9), (-0.3, 0.45), (0, 1.0)]) * 0.06 * rmax
    ax.fill(np.arctan2(hull[:, 0], hull[:, 1]), np.hypot(hull[:, 0], hull[:, 1]), color="#777777", alpha=0.6, zorder=1)


def _draw(ax: Axes, result: CapabilityResult, value: Callable[[CaseResult], np.ndarray]) -> None:
    """Intact filled, worst case bold red, other failures dashed. NaN (not held) leaves a gap."""
    colours = iter(_FAILURE_COLOURS)
    for name, case in result.cases.items():
        th, v = _closed(case.directions_deg, value(case))
        if name == "intact":
            ax.fill(th, np.nan_to_num(v, nan=0.0), color="#4c72b0", alpha=0.30, zorder=2)
            ax.plot(th, v, color="#1f3f7a", lw=1.8, label="intact", zorder=3)
        elif name == "worst":
            ax.plot(th, v, color="#c0392b", lw=1.8, ls="-", label="worst failure", zorder=4)
        else:
            ax.plot(th, v, color=next(colours, "#999999"), lw=0.9, ls="--", label=f"{name} lost", zorder=3)


def _figure_dp(result: CapabilityResult, ax: Axes) -> None:
    if result.options.level == "2-site":
        vmax = max(1.2, max(float(np.nanmax(c.fractions)) for c in result.cases.values()) * 1.05)
        _draw(ax, result, lambda c: c.fractions)
        th = np.linspace(0, 2 * np.pi, 181)
        ax.plot(th, np.ones_like(th), color="k", lw=0.8, ls=":", label="site")
        _style(ax, vmax, _nice_ticks(vmax), "site environment factor held (1 = the site)")
    else:
        _draw(ax, result, lambda c: c.dp_numbers.astype(float))
        _style(ax, 11.5, list(range(0, 12, 2)), "DP capability number")


def _figure_wind(result: CapabilityResult, ax: Axes) -> None:
    scale = result.vessel.speed_scale
    vmax = float(T.WIND_SPEED_M_S[-1]) / scale
    _draw(ax, result, lambda c: c.limiting_wind_m_s)
    unit = "m/s" if result.vessel.scale == 1.0 else f"m/s, model scale 1:{result.vessel.scale:g}"
    _style(ax, vmax * 1.04, _nice_ticks(vmax), f"limiting wind speed [{unit}]")


def _figure_power(result: CapabilityResult, ax: Axes) -> None:
    _draw(ax, result, lambda c: 100.0 * c.power_utilisation)
    where = "the site" if result.options.level == "2-site" else f"DP number {result.options.power_dp_number}"
    _style(ax, 105, [25, 50, 75, 100], f"power utilisation at {where} [%] (gap: not held)")


def _header(result: CapabilityResult) -> str:
    o = result.options
    level = {"1": "Level 1", "2": "Level 2", "2-site": "Level 2-site"}[o.level]
    factor = f"loads x {o.load_factor:g}" + (" (DNV 1.25" + (f" x f_dyn {o.f_dyn:g})" if o.f_dyn != 1 else ")")
                                             if o.dnv_allowance else f" (f_dyn {o.f_dyn:g}, no DNV allowance)")
    off = result.vessel.interactions.off
    what_if = f" - what-if: no {', '.join(off)}" if off else ""
    return f"{result.vessel.name} - DNV-ST-0111 {level} - {factor}{what_if}"


def _polar(fig: Figure, rect: tuple[float, float, float, float]) -> Axes:
    ax = fig.add_axes(rect, projection="polar")
    assert isinstance(ax, Axes)
    return ax


POLARS = ("capability_dp", "capability_wind", "power")


def save_polars(result: CapabilityResult, out_dir: Path, only: tuple[str, ...] = POLARS) -> list[Path]:
    """Write ``capability_dp.{png,svg}``, ``capability_wind.{png,svg}``, ``power.{png,svg}`` (or
    those of ``only``)."""
    paths = []
    for stem, draw in (("capability_dp", _figure_dp), ("capability_wind", _figure_wind), ("power", _figure_power)):
        if stem not in only:
            continue
        fig = plt.figure(figsize=(6.0, 6.8))
        ax = _polar(fig, (0.1, 0.17, 0.8, 0.66))
        draw(result, ax)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.05), ncol=4, fontsize=7, frameon=False)
        fig.text(0.5, 0.98, _header(result), ha="center", va="top", fontsize=9)
        if result.notation is not None:
            fig.text(0.5, 0.95, result.notation_text, ha="center", va="top", fontsize=10, weight="bold")
        fig.text(0.5, 0.012, "environment direction = where it comes from, clockwise from the bow",
                 ha="center", va="bottom", fontsize=7, color="#444444")
        for ext in ("png", "svg"):
            p = out_dir / f"{stem}.{ext}"
            fig.savefig(p, dpi=130)
            paths.append(p)
        plt.close(fig)
    return paths


def _failure_lines(result: CapabilityResult) -> list[str]:
    lines = []
    if result.notation is not None:
        lines.append("Notation L1(A, B, C, D): A/B intact, min within +-30 deg")
        lines.append("  of the bow / over 360 deg; C/D the same for the worst failure")
    groups = result.vessel.failure_groups
    if groups:
        lines.append("Failure groups: " + "; ".join(f"{g.name} = {', '.join(g.thrusters)}" for g in groups))
    if "worst" in result.cases:
        limiting = sorted({d.limiting_case for d in result.cases["worst"].directions})
        lines.append("Worst failure set by: " + ", ".join(limiting))
    return lines


def save_report(result: CapabilityResult, path: Path) -> Path:
    """One-page A4 PDF: header, the three polars, particulars and a per-direction table."""
    fig: Figure = plt.figure(figsize=(8.27, 11.69))
    fig.text(0.5, 0.975, _header(result), ha="center", fontsize=11, weight="bold")
    fig.text(0.5, 0.955, result.notation_text, ha="center", fontsize=12, color="#1f3f7a", weight="bold")
    for k, draw in enumerate((_figure_dp, _figure_wind)):
        ax = _polar(fig, (0.06 + 0.48 * k, 0.60, 0.40, 0.30))
        draw(result, ax)
        if k == 0:
            ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.06), ncol=5, fontsize=6, frameon=False)
    ax = _polar(fig, (0.06, 0.22, 0.40, 0.30))
    _figure_power(result, ax)
    v = result.vessel
    h = v.hull
    lines = [
        f"Vessel file: {Path(v.source).name}   scale 1:{v.scale:g}",
        f"Lpp {h.lpp_m:g} m  B {h.breadth_m:g} m  T {h.draft_m:g} m",
        f"A_F,wind {h.frontal_wind_area_m2:g} m2  A_L,wind {h.lateral_wind_area_m2:g} m2",
        f"A_L,current {h.lateral_current_area_m2:g} m2",
        "",
        "Thrusters:",
        *[f"  {t.name}: {t.type}, {t.propeller if t.type != 'tunnel' else t.tunnel_inlet + ' inlet'}, "
          f"D {t.diameter_m:g} m, {t.brake_power_kw:g} kW" for t in v.thrusters],
        "",
        *_failure_lines(result),
        "",
        "Load models:",
        *[f"  {k}: {Path(m).name if '/' in m else m}" for k, m in result.load_models.items()],
        "",
        f"Polygon approximation error: {100 * max(c.approximation_error for c in result.cases.values()):.2f} %",
        f"Zone combinations (intact): {result.cases['intact'].subproblems}",
        f"Run time: {result.elapsed_s:.2f} s",
    ]
    wrapped = [w for line in lines for w in (textwrap.wrap(line, 62, subsequent_indent="    ") or [""])]
    fig.text(0.53, 0.52, "\n".join(wrapped), fontsize=7, va="top", family="monospace")
    # per-direction table: intact and worst
    names = [n for n in ("intact", "worst") if n in result.cases]
    rows = []
    intact = result.cases["intact"]
    for k, d in enumerate(intact.directions):
        cells = [f"{d.direction_deg:g}"]
        for n in names:
            dd = result.cases[n].directions[k]
            cells += ["-" if dd.dp_number is None else str(dd.dp_number), f"{dd.fraction:.2f}"]
        rows.append(cells)
    header = ["dir"] + [f"{n} {c}" for n in names for c in ("DP", "frac")]
    half = (len(rows) + 1) // 2
    text = "  ".join(f"{c:>9}" for c in header) + "\n"
    text += "\n".join("  ".join(f"{c:>9}" for c in r) for r in rows[:half])
    fig.text(0.06, 0.17, text, fontsize=5.5, family="monospace", va="top")
    text2 = "  ".join(f"{c:>9}" for c in header) + "\n" + "\n".join("  ".join(f"{c:>9}" for c in r) for r in rows[half:])
    fig.text(0.53, 0.17, text2, fontsize=5.5, family="monospace", va="top")
    fig.savefig(path)
    plt.close(fig)
    return path


def save_correction(static: CapabilityResult, corrected: CapabilityResult, path: Path) -> Path:
    """The static capability (intact) and the same corrected with the database's f_dyn on one polar:
    DP numbers (Level 1/2) or the site factor (2-site); ``path`` without suffix gets .png and .svg."""
    site = static.options.level == "2-site"

    def value(c: CaseResult) -> np.ndarray:
        return c.fractions if site else c.dp_numbers.astype(float)

    fig = plt.figure(figsize=(6.0, 6.8))
    ax = _polar(fig, (0.1, 0.17, 0.8, 0.66))
    for result, colour, label, fill in ((static, "#1f3f7a", "static", True), (corrected, "#c0392b", "corrected with f_dyn",
                                                                           False)):
        c = result.cases["intact"]
        th, v = _closed(c.directions_deg, value(c))
        if fill:
            ax.fill(th, np.nan_to_num(v, nan=0.0), color="#4c72b0", alpha=0.25, zorder=2)
        ax.plot(th, v, color=colour, lw=1.8, label=label, zorder=3, marker="o" if len(th) < 8 else None)
    if site:
        vmax = max(1.2, 1.05 * max(float(np.nanmax(value(r.cases["intact"]))) for r in (static, corrected)))
        _style(ax, vmax, _nice_ticks(vmax), "site environment factor held (1 = the site)")
    else:
        _style(ax, 11.5, list(range(0, 12, 2)), "DP capability number")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.05), ncol=2, fontsize=7, frameon=False)
    fig.text(0.5, 0.98, _header(static), ha="center", va="top", fontsize=9)
    fig.text(0.5, 0.95, "corrected: the dynamic-factor database's f_dyn on the loads, per direction", ha="center",
             va="top", fontsize=8)
    paths = [path.with_suffix(f".{ext}") for ext in ("png", "svg")]
    for p in paths:
        fig.savefig(p, dpi=130)
    plt.close(fig)
    return paths[0]
