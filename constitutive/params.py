"""Parameter sets of the law: validated, immutable, JSON round-trip, presets.

A parameter file is the one exchange format of the toolkit: the law, the calibration, the FMU
build and the flow solvers all read it. Its layout::

    {"format": "granular-rheology/law-parameters", "format_version": 1,
     "parameters": {"law": "dry", "mu1": ..., ...},
     "provenance": {...}}          # optional: who made it and how (calibration settings, ...)

A bare ``{"law": ..., "mu1": ...}`` object is accepted too. Unknown or missing keys and values of
the wrong type are errors that name the file and the key.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

FORMAT = "granular-rheology/law-parameters"
FORMAT_VERSION = 1
LAWS = ("dry", "suspension")


@dataclass(frozen=True)
class LawParameters:
    """Constants of the three-time-scale law, SI units.

    ``law="dry"`` selects mu(I, Wi) (eqmu3), ``law="suspension"`` mu(J, Wi) (eqReferee).
    ``Gamma = 0`` (no structural relaxation) reduces both to the Bagnold-regime laws with a yield
    stress; ``Gamma > 0`` removes the yield stress (Newtonian creep at Wi << 1).
    """

    law: str = "dry"
    mu1: float = math.tan(math.radians(20.9))  #: quasi-static friction, tan(delta_S) [-]
    mu2: float = math.tan(math.radians(32.76))  #: dilute-limit friction, tan(delta_D) [-]
    I0: float = 0.279  #: inertial-number scale of eqmu3 [-]
    J0: float = 0.005  #: viscous-number scale of eqReferee [-]
    M: float = 0.0  #: Weissenberg scale of the structural term [-]
    Gamma: float = 0.0  #: structural relaxation rate [1/s]
    grain_diameter: float = 0.5e-3  #: d [m]
    grain_density: float = 2500.0  #: rho_p, grain material density [kg/m^3]
    packing_fraction: float = 0.6  #: phi of the flowing layer [-] (bulk density rho_p*phi)
    fluid_density: float = 0.0  #: rho_f of the interstitial fluid [kg/m^3] (0: dry)
    fluid_viscosity: float = 0.0  #: eta_f [Pa s], the default for suspension evaluations
    phi_m: float | None = None  #: maximal packing fraction of Boyer et al. (2011), if known
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ValueError(f"law must be one of {LAWS}, got {self.law!r}")
        for key in (
            "mu1", "mu2", "I0", "J0", "M", "Gamma", "grain_diameter", "grain_density",
            "packing_fraction", "fluid_density", "fluid_viscosity",
        ):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{key} must be a number, got {value!r}")
            if not math.isfinite(value):
                raise ValueError(f"{key} must be finite, got {value!r}")
            object.__setattr__(self, key, float(value))
        for key in ("mu1", "M", "Gamma", "fluid_density", "fluid_viscosity"):
            if getattr(self, key) < 0.0:
                raise ValueError(f"{key} must be >= 0, got {getattr(self, key)!r}")
        for key in ("I0", "J0", "grain_diameter", "grain_density"):
            if getattr(self, key) <= 0.0:
                raise ValueError(f"{key} must be > 0, got {getattr(self, key)!r}")
        if self.mu2 < self.mu1:
            raise ValueError(f"mu2 must be >= mu1, got mu1={self.mu1!r}, mu2={self.mu2!r}")
        if not 0.0 < self.packing_fraction < 0.64:
            raise ValueError(f"packing_fraction must lie in (0, 0.64), got {self.packing_fraction!r}")
        if self.fluid_density >= self.grain_density:
            raise ValueError(
                f"fluid_density must be below grain_density, got {self.fluid_density!r} "
                f">= {self.grain_density!r} (the grains would not settle)"
            )
        if self.phi_m is not None and (
            isinstance(self.phi_m, bool) or not isinstance(self.phi_m, (int, float))
        ):
            raise ValueError(f"phi_m must be a number or null, got {self.phi_m!r}")
        if self.phi_m is not None and not 0.0 < float(self.phi_m) < 0.64:
            raise ValueError(f"phi_m must lie in (0, 0.64), got {self.phi_m!r}")

    # -- derived quantities ----------------------------------------------------------------
    @property
    def x0(self) -> float:
        """The scale of the short-time term: I0 (dry) or J0 (suspension)."""
        return self.I0 if self.law == "dry" else self.J0

    @property
    def delta_S_deg(self) -> float:
        """Static friction angle atan(mu1) [deg] (appendix C)."""
        return math.degrees(math.atan(self.mu1))

    @property
    def delta_D_deg(self) -> float:
        """Dynamic friction angle atan(mu2) [deg] (appendix C)."""
        return math.degrees(math.atan(self.mu2))

    @property
    def has_yield_stress(self) -> bool:
        """True when the law carries a yield stress: Gamma = 0 (or M = 0) and mu1 > 0."""
        return self.mu1 > 0.0 and (self.Gamma == 0.0 or self.M == 0.0)

    def replace(self, **changes: Any) -> LawParameters:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # -- JSON ------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The parameters as a plain dict (the ``"parameters"`` object of a file)."""
        return dataclasses.asdict(self)

    def to_json(self, provenance: dict[str, Any] | None = None, indent: int = 2) -> str:
        """The full parameter-file text, with optional provenance."""
        doc: dict[str, Any] = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "parameters": self.to_dict(),
        }
        if provenance:
            doc["provenance"] = provenance
        return json.dumps(doc, indent=indent, sort_keys=False, allow_nan=False)

    def save(self, path: str | Path, provenance: dict[str, Any] | None = None) -> Path:
        """Write the parameter file (the text is built before the file is opened)."""
        text = self.to_json(provenance)
        p = Path(path)
        p.write_text(text + "\n", encoding="utf-8")
        return p

    @classmethod
    def from_dict(cls, data: Any, where: str = "parameters") -> LawParameters:
        """Build from a dict; unknown or missing keys raise ``ValueError`` naming ``where``."""
        if not isinstance(data, dict):
            raise ValueError(f"{where}: expected a JSON object, got {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {unknown}; known keys are {sorted(known)}")
        required = ("law", "mu1", "mu2")
        missing = [k for k in required if k not in data]
        if data.get("law") == "dry" and "I0" not in data:
            missing.append("I0")
        if data.get("law") == "suspension" and "J0" not in data:
            missing.append("J0")
        if missing:
            raise ValueError(f"{where}: missing key(s) {missing}")
        try:
            return cls(**data)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: {exc}") from None

    @classmethod
    def from_json(cls, text: str, where: str = "<string>") -> LawParameters:
        """Parse a parameter-file text (full layout or bare parameters object)."""
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{where}: not valid JSON ({exc})") from None
        if isinstance(doc, dict) and "format" in doc:
            if doc["format"] != FORMAT:
                raise ValueError(f"{where}: format must be {FORMAT!r}, got {doc['format']!r}")
            if doc.get("format_version") != FORMAT_VERSION:
                raise ValueError(
                    f"{where}: format_version {doc.get('format_version')!r} is not supported "
                    f"(this version reads {FORMAT_VERSION})"
                )
            if "parameters" not in doc:
                raise ValueError(f"{where}: missing key 'parameters'")
            return cls.from_dict(doc["parameters"], where=f"{where}: parameters")
        return cls.from_dict(doc, where=where)

    @classmethod
    def load(cls, path: str | Path) -> LawParameters:
        """Read a parameter file."""
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise ValueError(f"cannot read parameter file {str(p)!r}: {exc.strerror}") from None
        return cls.from_json(text, where=str(p))


def read_provenance(path: str | Path) -> dict[str, Any]:
    """The ``"provenance"`` object of a parameter file ({} when absent)."""
    doc = json.loads(Path(path).read_text(encoding="utf-8"))
    return dict(doc.get("provenance", {})) if isinstance(doc, dict) else {}


#: Glass beads in air, Jop, Forterre & Pouliquen, Nature 441, 727 (2006): mu_s = tan(20.9 deg),
#: mu2 = tan(32.76 deg), I0 = 0.279, d = 0.5 mm. The grain density 2500 kg/m^3 (soda-lime glass)
#: and phi = 0.6 are the usual values for such beads, not numbers from that paper.
GLASS_BEADS = LawParameters(
    law="dry",
    mu1=math.tan(math.radians(20.9)),
    mu2=math.tan(math.radians(32.76)),
    I0=0.279,
    grain_diameter=0.5e-3,
    grain_density=2500.0,
    packing_fraction=0.6,
    name="glass-beads",
    source="Jop, Forterre & Pouliquen, Nature 441, 727 (2006)",
)

#: Dense non-Brownian suspension of Boyer, Guazzelli & Pouliquen, PRL 107, 188301 (2011):
#: mu1 = 0.32, mu2 = 0.7, J0 = 0.005, phi_m = 0.585. Their PMMA spheres (d = 1.1 mm) in a
#: viscous oil; the grain and fluid densities and viscosity below are indicative, not theirs.
BOYER_SUSPENSION = LawParameters(
    law="suspension",
    mu1=0.32,
    mu2=0.7,
    J0=0.005,
    grain_diameter=1.1e-3,
    grain_density=1190.0,
    packing_fraction=0.55,
    fluid_density=1000.0,
    fluid_viscosity=2.15,
    phi_m=0.585,
    name="boyer-suspension",
    source="Boyer, Guazzelli & Pouliquen, PRL 107, 188301 (2011)",
)

PRESETS: dict[str, LawParameters] = {p.name: p for p in (GLASS_BEADS, BOYER_SUSPENSION)}


def preset(name: str) -> LawParameters:
    """A preset parameter set by name: ``"glass-beads"`` or ``"boyer-suspension"``."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"preset must be one of {sorted(PRESETS)}, got {name!r}") from None


def resolve(spec: str | Path | LawParameters | None) -> LawParameters:
    """A parameter set from a preset name, a file path, an instance, or None (glass beads)."""
    if spec is None:
        return GLASS_BEADS
    if isinstance(spec, LawParameters):
        return spec
    if str(spec) in PRESETS:
        return PRESETS[str(spec)]
    return LawParameters.load(spec)


__all__ = [
    "BOYER_SUSPENSION",
    "FORMAT",
    "GLASS_BEADS",
    "LAWS",
    "LawParameters",
    "PRESETS",
    "preset",
    "read_provenance",
    "resolve",
]
