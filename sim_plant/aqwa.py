"""Reader of an Ansys Aqwa-LINE listing (``ANALYSIS.LIS``): wave loads of one structure.

What is read (section banners of the listing):

* ``WAVE FREQUENCIES/PERIODS AND DIRECTIONS`` — the frequency [rad/s] and direction [deg] grid;
* ``GLOBAL PARAMETERS`` — water depth, density, gravity;
* ``MASS AND INERTIA PROPERTIES`` — mass and the centre of gravity;
* ``HYDRODYNAMIC PARAMETERS`` pages with ``ADDED  MASS`` — the 6x6 added mass per frequency;
* ``FROUDE KRYLOV + DIFFRACTION FORCES-VARIATION WITH WAVE PERIOD/FREQUENCY`` — first-order
  wave-exciting force RAO, amplitude and phase per direction, frequency and DOF;
* ``WAVE-DRIFT LOADS FOR UNIT WAVE AMPLITUDE**2`` — mean drift per amplitude², the QTF diagonal.

Aqwa's conventions, established from the MSV listing itself:

* **Axes.** Aqwa's fixed reference axes are parallel to the body frame of this project: X
  forward, Y to port, Z up. The hull mesh runs X = −5.5 … 103.3 m; the keel (Z = −6.5 m, the
  draft) runs from X = 3.6 m to 98.75 m ≈ Lpp = 98.70 m, so X = 0 is the aft perpendicular and
  Z = 0 the waterline. The body frame's origin (Lpp/2, centreline, base line) is therefore at
  Aqwa X = 49.35 m; only the origin differs, and the vertical offset does not enter 3-DOF loads.
* **Reference point.** Forces and moments are given at the centre of gravity (X = 47.351 m in
  the MSV listing, 2.0 m aft of Lpp/2), and phases are relative to the wave crest at the CoG:
  the head-sea surge force phase tends to +90° as ω → 0 (93.4° at 0.188 rad/s, 93.5° at
  0.298 rad/s), which is the long-wave Froude–Krylov limit for a wave referenced at the body; a
  reference at X = 0 would give 90° − k·47 m (80° and 66°).
* **Direction.** The direction a wave *travels to*, counter-clockwise from +X: the mean surge
  drift is negative at ±180° (head seas push the ship aft) and positive at 0°, the sway drift is
  positive at +90° (pushed to port, the wave goes to +Y). In DNV terms (coming from, clockwise
  from the bow) α = 180° − θ_Aqwa.
* **Phase.** A phase *lag* in degrees: F(t) = A·cos(ωt − φ) for a wave η(t) = a·cos(ωt) at the
  reference point. For a long wave travelling to −X (head seas) the Froude–Krylov surge force
  is ρgakV·sin(ωt) = ρgakV·cos(ωt − 90°): it lags the crest by 90°, and Aqwa prints +93°; at 0°
  (travelling to +X) the force leads and Aqwa prints −90°. As a complex RAO, H = A·e^{−iφ} with
  F = Re(H·a·e^{iωt}).

:func:`wave_load_table` converts all this at one boundary into this project's conventions
(:class:`sim_plant.waves.WaveLoadTable`): loads at the body origin, phases relative to the wave
at the body origin, DNV directions, and Froude-scaled to the vessel's scale and water density.
"""

from __future__ import annotations

import gzip
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from static_tool.errors import InputError

from .waves import WaveLoadTable, froude_scale

Array = NDArray[np.float64]
CArray = NDArray[np.complex128]

_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[Ee][-+]?\d+)?")
_DOFS = ("X", "Y", "Z", "RX", "RY", "RZ")
_DRIFT_DOFS = {"SURGE(X)": 0, "SWAY(Y)": 1, "HEAVE(Z)": 2, "ROLL(RX)": 3, "PITCH(RY)": 4, "YAW(RZ)": 5}
_FKD = "FROUDE KRYLOV + DIFFRACTION FORCES-VARIATION WITH WAVE PERIOD/FREQUENCY"


def _squeeze(line: str) -> str:
    """A banner such as ``* * * * W A V E - D R I F T ...`` without its letter spacing."""
    return re.sub(r"\s+", "", line)


@dataclass(frozen=True)
class AqwaListing:
    """The wave loads of structure 1 (the only one) as printed by Aqwa (full scale, Aqwa's conventions).

    Arrays are indexed ``[direction, frequency, dof]`` with DOF order X, Y, Z, RX, RY, RZ.
    Forces in N, moments in N·m, per metre of wave amplitude (first order) or per m² (drift).
    """

    source: str
    frequencies_rad_s: Array           # (n_f,) as in the frequency table (5 decimals)
    directions_deg: Array              # (n_d,) travel direction, CCW from +X, as printed
    water_depth_m: float
    water_density_kg_m3: float
    gravity_m_s2: float
    mass_kg: float
    cog_m: Array                       # (3,) Aqwa axes
    added_mass: Array                  # (n_f, 6, 6) [kg, kg·m, kg·m²]
    excitation_amplitude: Array        # (n_d, n_f, 6) [N/m, N·m/m]
    excitation_phase_deg: Array        # (n_d, n_f, 6) phase lag [deg]
    drift: Array                       # (n_d, n_f, 6) [N/m², N·m/m²]

    @property
    def excitation_rao(self) -> CArray:
        """Complex first-order RAO H = A·e^{−iφ} (F = Re(H·a·e^{iωt}), wave crest at the CoG)."""
        return np.asarray(self.excitation_amplitude * np.exp(-1j * np.deg2rad(self.excitation_phase_deg)), dtype=complex)


def _read_text(path: Path) -> str:
    try:
        if path.suffix == ".gz":
            with gzip.open(path, "rt", encoding="latin-1") as fh:
                return fh.read()
        return path.read_text(encoding="latin-1")
    except OSError as exc:
        raise InputError(str(path), "<file>", str(path), f"cannot read the Aqwa listing ({exc.strerror})") from exc


def _nearest(values: Array, x: float, tol: float, src: str, where: str) -> int:
    i = int(np.argmin(np.abs(values - x)))
    if abs(values[i] - x) > tol:
        raise InputError(src, where, x, f"not one of the listing's frequencies {values.tolist()}")
    return i


def read_aqwa_listing(path: str | Path) -> AqwaListing:
    """Read an Aqwa-LINE listing (plain or ``.gz``); see the module docstring for what and how.

    Raises
    ------
    InputError
        When the file cannot be read or a section the simulator needs is missing or incomplete
        (naming the file and the section).
    """
    p = Path(path)
    src = str(p)
    lines = _read_text(p).splitlines()
    squeezed = [_squeeze(ln) for ln in lines]

    if any("FORSTRUCTURE2" in s for s in squeezed):
        raise InputError(src, "STRUCTURE 2", "<present>", "listings of several structures are not supported")
    freqs, dirs = _read_grid(lines, squeezed, src)
    n_f, n_d = len(freqs), len(dirs)
    depth = _read_scalar(lines, "WATER  DEPTH", src)
    rho = _read_scalar(lines, "DENSITY  OF  WATER", src)
    g = _read_scalar(lines, "ACCELERATION  DUE  TO GRAVITY", src)
    mass, cog = _read_mass(lines, squeezed, src)

    added = np.full((n_f, 6, 6), np.nan)
    amp = np.full((n_d, n_f, 6), np.nan)
    pha = np.full((n_d, n_f, 6), np.nan)
    drift = np.full((n_d, n_f, 6), np.nan)

    i = 0
    while i < len(lines):
        line = lines[i]
        if "WAVE PERIOD =" in line and "WAVE FREQUENCY =" in line:
            i = _read_added_mass(lines, i, freqs, added, src)
            continue
        if line.strip() == _FKD:
            i = _read_excitation(lines, i + 1, freqs, dirs, amp, pha, src)
            continue
        if squeezed[i].startswith("****WAVE-DRIFTLOADSFORUNITWAVEAMPLITUDE**2"):
            i = _read_drift(lines, i + 1, freqs, dirs, drift, src)
            continue
        i += 1

    for name, arr in (("FROUDE KRYLOV + DIFFRACTION FORCES", amp), ("WAVE-DRIFT LOADS", drift)):
        if np.isnan(arr[..., [0, 1, 5]]).any():
            missing = int(np.isnan(arr[..., [0, 1, 5]]).sum())
            raise InputError(src, name, f"{missing} values missing", "section absent or incomplete for surge/sway/yaw")
    return AqwaListing(
        source=src,
        frequencies_rad_s=freqs,
        directions_deg=dirs,
        water_depth_m=depth,
        water_density_kg_m3=rho,
        gravity_m_s2=g,
        mass_kg=mass,
        cog_m=cog,
        added_mass=added,
        excitation_amplitude=amp,
        excitation_phase_deg=pha,
        drift=drift,
    )


def _numbers(line: str) -> list[float]:
    return [float(x) for x in _NUMBER.findall(line)]


def _read_grid(lines: list[str], squeezed: list[str], src: str) -> tuple[Array, Array]:
    start = next((i for i, s in enumerate(squeezed) if s.startswith("****WAVEFREQUENCIES/PERIODSANDDIRECTIONS")), None)
    if start is None:
        raise InputError(src, "WAVE FREQUENCIES/PERIODS AND DIRECTIONS", "<missing>", "section not found")
    freqs: list[float] = []
    i = start + 1
    while i < len(lines) and "DIRECTIONS" not in lines[i]:
        nums = _numbers(lines[i])
        # rows: [structure] index rad/s Hz period wave-number wave-length element-size D/L k*D
        if len(nums) in (9, 10):
            k = len(nums) - 9
            if nums[k] == len(freqs) + 1:
                freqs.append(nums[k + 1])
        i += 1
    # the direction numbers sit between the two dashed lines that follow the "DIRECTIONS" header
    while i < len(lines) and not lines[i].strip().startswith("---"):
        i += 1
    dirs: list[float] = []
    i += 1
    while i < len(lines) and not lines[i].strip().startswith("---"):
        dirs.extend(_numbers(lines[i]))
        i += 1
    if not freqs or not dirs:
        raise InputError(src, "WAVE FREQUENCIES/PERIODS AND DIRECTIONS", "<empty>", "no frequencies or directions")
    return np.array(freqs), np.array(dirs)


def _read_scalar(lines: list[str], label: str, src: str) -> float:
    for ln in lines:
        if label in ln and "=" in ln:
            return float(_numbers(ln.split("=")[-1])[0])
    raise InputError(src, label.replace("  ", " "), "<missing>", "not found in GLOBAL PARAMETERS")


def _read_mass(lines: list[str], squeezed: list[str], src: str) -> tuple[float, Array]:
    start = next((i for i, s in enumerate(squeezed) if "MASSANDINERTIAPROPERTIESOFSTRUCTURE1" in s), None)
    if start is None:
        raise InputError(src, "MASS AND INERTIA PROPERTIES", "<missing>", "section not found")
    mass = math.nan
    for ln in lines[start:start + 60]:
        if "T O T A L" in ln:
            mass = _numbers(ln)[1]
        if "CENTRE OF GRAVITY" in ln:
            return mass, np.array(_numbers(ln)[:3])
    raise InputError(src, "CENTRE OF GRAVITY", "<missing>", "not found after MASS AND INERTIA PROPERTIES")


def _read_added_mass(lines: list[str], i: int, freqs: Array, added: Array, src: str) -> int:
    """The ``ADDED  MASS`` matrix of the page headed at line ``i`` (if this page has one)."""
    f = float(lines[i].split("WAVE FREQUENCY =")[1].split()[0])
    j = i + 1
    while j < len(lines) and j < i + 12 and "ADDED  MASS" not in lines[j]:
        j += 1
    if j >= len(lines) or "ADDED  MASS" not in lines[j]:
        return i + 1
    k = _nearest(freqs, f, 1e-3, src, "ADDED MASS, WAVE FREQUENCY")
    row = 0
    j += 1
    while j < len(lines) and row < 6:
        parts = lines[j].split()
        if parts and parts[0] == _DOFS[row] and len(parts) == 7:
            added[k, row] = [float(x) for x in parts[1:]]
            row += 1
        j += 1
    return j


def _page_end(text: str) -> bool:
    """A page break, or the banner of another section (not the "FOR STRUCTURE" sub-banner)."""
    return text == "1" or (text.startswith("* * * *") and "S T R U C T U R E" not in text)


def _read_excitation(lines: list[str], i: int, freqs: Array, dirs: Array, amp: Array, pha: Array, src: str) -> int:
    """Rows of one ``FROUDE KRYLOV + DIFFRACTION`` page: [period freq [direction]] (amp phase)x6."""
    d_index = -1
    while i < len(lines):
        text = lines[i].strip()
        if _page_end(text):
            return i
        nums = _numbers(text) if text and (text[0].isdigit() or text[0] == "-") and "E" in text else []
        if len(nums) in (14, 15):
            if len(nums) == 15:
                d_index = int(np.argmin(np.abs(dirs - nums[2])))
                if abs(dirs[d_index] - nums[2]) > 1e-6:
                    raise InputError(src, _FKD, nums[2], "direction not in the listing's direction table")
            if d_index < 0:
                raise InputError(src, _FKD, text, "row before the first direction")
            k = _nearest(freqs, nums[1], 2e-3, src, f"{_FKD}, FREQ")
            vals = nums[-12:]
            amp[d_index, k] = vals[0::2]
            pha[d_index, k] = vals[1::2]
        i += 1
    return i


def _read_drift(lines: list[str], i: int, freqs: Array, dirs: Array, drift: Array, src: str) -> int:
    """One ``WAVE-DRIFT LOADS`` page: a header row of directions, a DOF label, rows freq + values."""
    page_dirs: list[int] = []
    dof = -1
    while i < len(lines):
        text = lines[i].strip()
        if _page_end(text):
            return i
        if text.startswith("DUE TO"):
            vals = _numbers(text.split(")", 1)[1])
            page_dirs = [int(np.argmin(np.abs(dirs - v))) for v in vals]
            if any(abs(dirs[j] - v) > 1e-6 for j, v in zip(page_dirs, vals)):
                raise InputError(src, "WAVE-DRIFT LOADS", vals, "directions not in the listing's direction table")
        elif text.replace(" ", "") in _DRIFT_DOFS:
            dof = _DRIFT_DOFS[text.replace(" ", "")]
        elif dof >= 0 and page_dirs and text and text[0].isdigit():
            nums = _numbers(text)
            if len(nums) == len(page_dirs) + 1:
                k = _nearest(freqs, nums[0], 2e-3, src, "WAVE-DRIFT LOADS, FREQUENCY")
                drift[page_dirs, k, dof] = nums[1:]
        i += 1
    return i


def wave_load_table(
    listing: AqwaListing,
    *,
    body_origin_m: tuple[float, float],
    scale: float,
    water_density_kg_m3: float,
) -> WaveLoadTable:
    """The listing's surge/sway/yaw loads in this project's conventions, at the vessel's scale.

    Parameters
    ----------
    listing
        As read by :func:`read_aqwa_listing` (full scale, Aqwa conventions).
    body_origin_m
        Position of the body-frame origin (Lpp/2, centreline) in Aqwa's X, Y axes [m, as in the
        listing, i.e. full scale].
    scale
        Length scale ratio full/model λ of the vessel (1 for a full-scale vessel).
    water_density_kg_m3
        Density of the vessel's water [kg/m³]; loads scale with it (Froude, with density ratio).

    Returns
    -------
    WaveLoadTable
        RAO [N/m, N/m, N·m/m] referenced to the wave at the body origin and drift [N/m², N/m²,
        N·m/m²] about the body origin, on directions α = 180° − θ_Aqwa (coming from, clockwise
        from the bow), ascending in [0°, 360°); of the duplicate −180° ≡ 180° the first listed (−180°)
        is kept (the MSV listing prints the two 0.1–1 % apart).
    """
    theta = np.deg2rad(listing.directions_deg)
    alpha_deg = np.mod(180.0 - listing.directions_deg, 360.0)
    alpha_deg = np.where(np.isclose(alpha_deg, 360.0), 0.0, alpha_deg)
    order = np.unique(np.round(alpha_deg, 6), return_index=True)[1]
    order = order[np.argsort(alpha_deg[order])]

    d_xy = np.asarray(listing.cog_m[:2]) - np.asarray(body_origin_m, dtype=float)   # CoG from origin
    k = listing.frequencies_rad_s**2 / listing.gravity_m_s2      # deep water (listing depth ≫ λ)
    # the wave crest at the CoG arrives k·(e·d) later than at the origin: H_O = H_G e^{-ik e·d}
    e_dot_d = np.cos(theta)[:, None] * d_xy[0] + np.sin(theta)[:, None] * d_xy[1]
    shift = np.exp(-1j * k[None, :] * e_dot_d)

    h = listing.excitation_rao[..., [0, 1, 5]] * shift[..., None]
    dr = listing.drift[..., [0, 1, 5]].astype(float)
    # moments from the CoG to the body origin: M_O = M_G + d_x F_y − d_y F_x
    h[..., 2] = h[..., 2] + d_xy[0] * h[..., 1] - d_xy[1] * h[..., 0]
    dr[..., 2] = dr[..., 2] + d_xy[0] * dr[..., 1] - d_xy[1] * dr[..., 0]

    full = WaveLoadTable(
        frequencies_rad_s=listing.frequencies_rad_s.copy(),
        directions_rad=np.deg2rad(alpha_deg[order]),
        rao=h[order],
        drift=dr[order],
        source=listing.source,
    )
    return froude_scale(full, 1.0 / scale, water_density_kg_m3 / listing.water_density_kg_m3)
