"""Named material presets: inks (the droplet) and substrates, SI units, every number with its source.

``cases.droplet_impact`` selects them with ``--set fluid=NAME`` / ``--set substrate=NAME``: a preset fills the
material parameters that are not given explicitly (an explicit ``--set young=...`` still wins); ``warpsph
materials`` lists them. A substrate's ``strength`` and ``criterion`` feed the failure check (``failure``):
brittle solids (ceramics, glass, silicon) against their tensile strength by the largest principal stress (Rankine),
ductile ones (metals, polyimide) against their yield strength by the von Mises stress.

Properties are room-temperature values for substrates (the substrate starts at 20 C and, over a microsecond
impact, warms by tens of kelvin in a micrometre-thin layer) and values at ``temperature_c`` for inks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class Ink:
    """A droplet liquid. density [kg/m^3], specific_heat [J/(kg K)], conductivity [W/(m K)], viscosity [Pa s],
    surface_tension [N/m], all at temperature_c [C]; liquid between melting_c and boiling_c [C] (1 atm)."""

    name: str
    description: str
    density: float
    specific_heat: float
    conductivity: float
    viscosity: float
    surface_tension: float
    temperature_c: float
    melting_c: float
    boiling_c: float
    source: str


@dataclass(frozen=True)
class SubstrateMaterial:
    """A substrate solid. density [kg/m^3], specific_heat [J/(kg K)], conductivity [W/(m K)], young [Pa], poisson
    [-], expansion [1/K]; strength [Pa] (tensile strength for criterion 'max_principal', yield strength for
    'von_mises')."""

    name: str
    description: str
    density: float
    specific_heat: float
    conductivity: float
    young: float
    poisson: float
    expansion: float
    strength: float
    criterion: str
    source: str


CRITERIA = {"max_principal": "largest principal stress (tensile) against the tensile strength (brittle: Rankine)",
            "von_mises": "von Mises stress against the yield strength (ductile)"}

INKS = {m.name: m for m in (
    Ink("water", "water at 100 C", density=958.35, specific_heat=4215.7, conductivity=0.6791, viscosity=2.818e-4,
        surface_tension=0.05891, temperature_c=100.0, melting_c=0.0, boiling_c=100.0,
        source="CRC Handbook of Chemistry and Physics, 97th ed., 'Properties of water in the range 0-100 C' "
               "(IAPWS-95 density and c_p, IAPWS 2008 viscosity, IAPWS 2011 conductivity, IAPWS 2014 surface "
               "tension), at 100 C"),
    Ink("ethanol", "ethanol at 25 C", density=784.9, specific_heat=2438.0, conductivity=0.167, viscosity=1.074e-3,
        surface_tension=0.02197, temperature_c=25.0, melting_c=-114.1, boiling_c=78.3,
        source="CRC Handbook of Chemistry and Physics, 97th ed.: density 0.7849 g/cm^3, c_p 112.3 J/(mol K) / "
               "46.07 g/mol, viscosity 1.074 mPa s, surface tension 21.97 mN/m, conductivity 0.167 W/(m K) "
               "(thermal conductivity of liquids table), all at 25 C"),
    Ink("tin", "molten tin (lead-free solder base) at 250 C", density=6980.0, specific_heat=250.0, conductivity=30.0,
        viscosity=1.85e-3, surface_tension=0.56, temperature_c=250.0, melting_c=231.9, boiling_c=2602.0,
        source="Smithells Metals Reference Book, 8th ed. (2004), ch. 14 (liquid metals): density 6.98 g/cm^3 and "
               "surface tension 0.56 N/m near the melting point, c_p 250 J/(kg K), conductivity 30 W/(m K); "
               "viscosity 1.85 mPa s at the melting point (Assael et al., J. Phys. Chem. Ref. Data 39 (2010) "
               "033105)"),
    Ink("silver_ink", "silver-nanoparticle ink, 30-35 wt% Ag in triethylene glycol monomethyl ether, at 25 C",
        density=1450.0, specific_heat=1430.0, conductivity=0.21, viscosity=0.014, surface_tension=0.0375,
        temperature_c=25.0, melting_c=-44.0, boiling_c=249.0,
        source="Sigma-Aldrich 736465 datasheet: density 1.45 g/mL, viscosity 10-18 mPa s (mid-range 14 used), "
               "surface tension 35-40 mN/m (37.5 used); solvent TGME freezes at -44 C, boils at 249 C; c_p and "
               "conductivity are ESTIMATES (no datasheet value): mass-weighted c_p of 32.5 wt% Ag (235 J/(kg K)) and "
               "TGME (~2000 J/(kg K)), Maxwell's model for ~3 vol% Ag in TGME (~0.19 W/(m K))"),
)}

SUBSTRATES = {m.name: m for m in (
    SubstrateMaterial(
        "alumina", "alumina (the paper's 'typical alumina'; the default)", density=3950.0, specific_heat=900.0,
        conductivity=10.0, young=300.0e9, poisson=0.21, expansion=8.1e-6, strength=267.0e6, criterion="max_principal",
        source="Park & Zohdi 2019 Sec. 6.3 (rho, c, k, E, nu, alpha: the run's defaults); tensile strength 267 MPa "
               "at 20 C: Munro, J. Am. Ceram. Soc. 80 (1997) 1919, 'Evaluated material properties for a sintered "
               "alpha-alumina' (>= 99.5 % Al2O3)"),
    SubstrateMaterial(
        "silicon", "single-crystal silicon, (001) wafer, in-plane [100]", density=2329.0, specific_heat=705.0,
        conductivity=148.0, young=130.0e9, poisson=0.28, expansion=2.6e-6, strength=300.0e6,
        criterion="max_principal",
        source="rho, c_p 0.705 J/(g K), k 148 W/(m K): CRC Handbook 97th ed.; E 130 GPa and nu 0.28 along [100]: "
               "Hopcroft, Nix & Kenny, J. MEMS 19 (2010) 229; alpha 2.6e-6 /K at 300 K: Okada & Tokumaru, J. Appl. "
               "Phys. 56 (1984) 314; tensile strength 300 MPa is a CONSERVATIVE DESIGN VALUE: measured fracture "
               "strength depends on the surface finish, from ~7 GPa flaw-free (Petersen, Proc. IEEE 70 (1982) 420) "
               "down to a few hundred MPa for sawn or diced wafers; give --set strength=... for your wafers"),
    SubstrateMaterial(
        "glass", "soda-lime float glass (annealed)", density=2500.0, specific_heat=720.0, conductivity=1.0,
        young=70.0e9, poisson=0.2, expansion=9.0e-6, strength=45.0e6, criterion="max_principal",
        source="EN 572-1:2012 (glass in building, soda lime silicate float glass): rho 2500 kg/m^3, E 70 GPa, "
               "nu 0.2, c 720 J/(kg K), k 1 W/(m K), alpha 9e-6 /K, characteristic bending strength 45 MPa"),
    SubstrateMaterial(
        "polyimide", "polyimide film (DuPont Kapton HN)", density=1420.0, specific_heat=1090.0, conductivity=0.12,
        young=2.5e9, poisson=0.34, expansion=20.0e-6, strength=69.0e6, criterion="von_mises",
        source="DuPont Kapton HN general specifications (at 23 C): density 1.42 g/cm^3, c 1.09 J/(g K), k 0.12 "
               "W/(m K), tensile modulus 2.5 GPa, Poisson's ratio 0.34, CTE 20 ppm/C (-14 to 38 C), yield point at "
               "3 % 69 MPa (ultimate tensile strength 231 MPa)"),
    SubstrateMaterial(
        "steel", "austenitic stainless steel AISI 304, annealed", density=8000.0, specific_heat=500.0,
        conductivity=16.2, young=193.0e9, poisson=0.29, expansion=17.3e-6, strength=215.0e6, criterion="von_mises",
        source="ASM Handbook / MatWeb 'AISI Type 304 Stainless Steel' (annealed): density 8.00 g/cm^3, E 193 GPa, "
               "nu 0.29, k 16.2 W/(m K) at 100 C, c_p 500 J/(kg K), CTE 17.3 um/(m C) over 0-100 C, 0.2 % yield "
               "strength 215 MPa (ultimate 505 MPa)"),
)}


def _lookup(table: dict, key: str, name: str, hint: str = ""):
    if name not in table:
        raise ValueError(f"{key} must be one of {', '.join(table)}{hint}, got {name!r}")
    return table[name]


def ink(name: str, key: str = "fluid") -> Ink:
    """The ink preset ``name``; ValueError naming ``key`` and the allowed names otherwise (a case that takes ''
    for the paper's ink does not call this for '')."""
    return _lookup(INKS, key, name, " (or '' for the paper's values)")


def substrate(name: str, key: str = "substrate") -> SubstrateMaterial:
    """The substrate preset ``name`` (alumina holds the paper's values); ValueError naming ``key`` and the allowed
    names otherwise."""
    return _lookup(SUBSTRATES, key, name, " (alumina holds the paper's values)")


def check(material) -> None:
    """ValueError unless every number of the preset is finite and positive (nu in (0, 0.5), a known criterion)."""
    for f in fields(material):
        value = getattr(material, f.name)
        if isinstance(value, float) and f.name not in ("temperature_c", "melting_c", "boiling_c"):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"material {material.name!r}: {f.name} must be finite and positive, got {value!r}")
    if isinstance(material, SubstrateMaterial):
        if not 0 < material.poisson < 0.5:
            raise ValueError(f"material {material.name!r}: poisson must be in (0, 0.5), got {material.poisson}")
        if material.criterion not in CRITERIA:
            raise ValueError(f"material {material.name!r}: criterion must be one of {', '.join(CRITERIA)}")
    elif not material.melting_c <= material.temperature_c <= material.boiling_c:
        raise ValueError(f"material {material.name!r}: temperature_c outside its liquid range")


def describe() -> str:
    """The presets as text (``warpsph materials``)."""
    lines = ["inks (--set fluid=NAME; properties at the ink's temperature):"]
    for m in INKS.values():
        lines.append(f"  {m.name}: {m.description}")
        lines.append(f"      density {m.density:g} kg/m^3, specific heat {m.specific_heat:g} J/(kg K), conductivity "
                     f"{m.conductivity:g} W/(m K), viscosity {m.viscosity:g} Pa s, surface tension "
                     f"{m.surface_tension:g} N/m, at {m.temperature_c:g} C (liquid {m.melting_c:g} to "
                     f"{m.boiling_c:g} C)")
        lines.append(f"      source: {m.source}")
    lines.append("substrates (--set substrate=NAME; at room temperature):")
    for m in SUBSTRATES.values():
        lines.append(f"  {m.name}: {m.description}")
        lines.append(f"      density {m.density:g} kg/m^3, specific heat {m.specific_heat:g} J/(kg K), conductivity "
                     f"{m.conductivity:g} W/(m K), E {m.young / 1e9:g} GPa, nu {m.poisson:g}, expansion "
                     f"{m.expansion:g} 1/K, strength {m.strength / 1e6:g} MPa ({m.criterion}: "
                     f"{CRITERIA[m.criterion]})")
        lines.append(f"      source: {m.source}")
    return "\n".join(lines)
