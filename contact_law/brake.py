"""Brake's elastoplastic normal contact law and the Hertz law, in numpy (docs/model.md section 2).

The independent reference for the YADE plugin (contact_law/Brake.cpp) and the source of pair
constants (R*, E*, d_y, F_y, stiffnesses) for the analysis. SI units throughout; overlaps d > 0.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from scipy import integrate

#: Constant of the yield overlap d_y = R*/0.3842 (pi sigma_y / (2 E*))^2 (docs/model.md section 2); the
#: C++ law's (both engines) is yield_constant in contact_law/brake_law.hpp.
YIELD_CONSTANT = 0.3842
#: Largest overlap, as a fraction of the smaller diameter, for which the model is meaningful.
MAX_OVERLAP_FRACTION = 0.25

#: The materials, one JSON file each (NAME.json): the six values of Material in SI units and a
#: "source" saying where they come from. A campaign or a run names one by its file's stem.
MATERIALS_DIR = Path(__file__).resolve().parent / "materials"
_ROOT = MATERIALS_DIR.parents[1]  # the repository, from which messages name a file
#: The study's material (docs/model.md section 1), and the one the plugin's compiled defaults hold.
DEFAULT_MATERIAL = "brass260"
#: The values of a material, as Material and its files name them.
FIELDS = ("young", "poisson", "density", "sigma_y", "n", "p0")


@dataclass(frozen=True)
class Material:
    """An elastoplastic material: young (Pa), poisson, density (kg/m^3), sigma_y (Pa), Meyer
    exponent n, plastic-flow contact pressure p0 (Pa). Invalid values raise ValueError."""

    young: float
    poisson: float
    density: float
    sigma_y: float
    n: float
    p0: float

    def __post_init__(self):
        check_material(**asdict(self))

    @classmethod
    def from_file(cls, path) -> "Material":
        """The material of a JSON file; anything but its six values as numbers, a "source" text and
        "_"-prefixed comments is refused, in one line naming the file and the field."""
        path = Path(path)
        try:
            values = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise ValueError(f"{_shown(path)}: not a readable JSON file: {error}") from None
        if not isinstance(values, dict):
            raise ValueError(f"{_shown(path)}: must hold a JSON object of the fields {', '.join(FIELDS)}")
        unknown = [k for k in values if k not in FIELDS and k != "source" and not k.startswith("_")]
        missing = [k for k in (*FIELDS, "source") if k not in values]
        if unknown:
            raise ValueError(f"{_shown(path)}: unknown field {unknown[0]!r} (known: {', '.join(FIELDS)}, source)")
        if missing:
            raise ValueError(f"{_shown(path)}: missing field {missing[0]!r}")
        if not isinstance(values["source"], str) or not values["source"].strip():
            raise ValueError(f"{_shown(path)}: source must say where the values come from, got {values['source']!r}")
        for key in FIELDS:
            value = values[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{_shown(path)}: {key} must be a finite number, got {value!r}")
        try:  # on the values as written, so that the message quotes them
            check_material(**{key: values[key] for key in FIELDS})
        except ValueError as error:  # check_material's message starts with the field's name
            raise ValueError(f"{_shown(path)}: {error}") from None
        return cls(**{key: float(values[key]) for key in FIELDS})

    @classmethod
    def named(cls, name: str = DEFAULT_MATERIAL) -> "Material":
        """The material of contact_law/materials/NAME.json (material_file refuses an unknown name)."""
        return cls.from_file(material_file(name))

    @classmethod
    def brass260(cls) -> "Material":
        """The study's brass 260 (contact_law/materials/brass260.json, shared with the plugin)."""
        return cls.named(DEFAULT_MATERIAL)

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def E_star(self) -> float:
        """Effective modulus of a contact of two bodies of this material, E / (2 (1 - nu^2))."""
        return self.young / (2.0 * (1.0 - self.poisson**2))


def material_names() -> tuple[str, ...]:
    """The materials there are: the stems of contact_law/materials/*.json."""
    return tuple(sorted(p.stem for p in MATERIALS_DIR.glob("*.json")))


def material_file(name: str) -> Path:
    """The file of the material called `name`; an unknown name is refused with the known ones."""
    if not (isinstance(name, str) and name and "/" not in name and not name.startswith(".")):
        raise ValueError(f"material must be the name of a file of {_shown(MATERIALS_DIR)} without .json, got {name!r}")
    path = MATERIALS_DIR / f"{name}.json"
    if not path.is_file():
        raise ValueError(f"unknown material {name!r}: no file {_shown(path)} (known: {', '.join(material_names())})")
    return path


def _shown(path: Path) -> str:
    """A path as a message shows it: from the repository's root when it is inside it."""
    try:
        return str(Path(path).resolve().relative_to(_ROOT))
    except ValueError:
        return str(path)


def check_material(young, poisson, density, sigma_y, n, p0):
    """Raise ValueError naming the first attribute that makes the law meaningless."""
    if not young > 0:
        raise ValueError(f"young must be > 0 Pa, got {young}")
    if not -1.0 < poisson < 0.5:
        raise ValueError(f"poisson must lie in (-1, 0.5), got {poisson}")
    if not density > 0:
        raise ValueError(f"density must be > 0 kg/m^3, got {density}")
    if not sigma_y > 0:
        raise ValueError(f"sigma_y must be > 0 Pa, got {sigma_y}")
    if not n >= 2.0:
        raise ValueError(f"n (Meyer exponent) must be >= 2, got {n}")
    # d_p > d_y  <=>  9 p0^2 > sigma_y^2 / 0.3842, independently of R* and E*.
    p0_min = sigma_y / (3.0 * math.sqrt(YIELD_CONSTANT))
    if not p0 > p0_min:
        raise ValueError(
            f"p0 must exceed sigma_y/(3 sqrt(0.3842)) = {p0_min:.6g} Pa so that full plastic flow "
            f"starts after yield (d_p > d_y), got {p0}")


@dataclass(frozen=True)
class Pair:
    """The constants of one contact between bodies of radii R1 and R2 (math.inf: a flat wall)."""

    E_star: float
    R_star: float
    d_y: float
    F_y: float
    d_p: float
    a_p: float
    n: float
    p0: float

    @classmethod
    def of(cls, material: Material, R1: float, R2: float = math.inf) -> "Pair":
        if not (R1 > 0 and R2 > 0):
            raise ValueError(f"radii must be > 0, got {R1}, {R2}")
        R_star = 1.0 / (1.0 / R1 + 1.0 / R2)
        E_star = material.E_star
        d_y = R_star / YIELD_CONSTANT * (math.pi * material.sigma_y / (2.0 * E_star)) ** 2
        d_p = (3.0 * math.pi * material.p0 / (2.0 * E_star)) ** 2 * R_star
        F_y = 4.0 / 3.0 * E_star * math.sqrt(R_star) * d_y**1.5
        return cls(E_star, R_star, d_y, F_y, d_p, math.sqrt(2.0 * R_star * d_p),
                   material.n, material.p0)

    # --- elastic reference -------------------------------------------------------------------
    def hertz(self, d):
        """F_H(d) = 4/3 E* sqrt(R*) d^1.5 (zero for d <= 0)."""
        d = np.clip(np.asarray(d, dtype=float), 0.0, None)
        return 4.0 / 3.0 * self.E_star * math.sqrt(self.R_star) * d**1.5

    def hertz_stiffness(self, d):
        """dF_H/dd = 2 E* sqrt(R* d)."""
        d = np.clip(np.asarray(d, dtype=float), 0.0, None)
        return 2.0 * self.E_star * np.sqrt(self.R_star * d)

    # --- virgin loading ----------------------------------------------------------------------
    def loading(self, d):
        """F_L(d): Hertz up to d_y, then the sech blend towards full plastic flow, capped by Hertz."""
        d = np.asarray(d, dtype=float)
        F_H = self.hertz(d)
        with np.errstate(over="ignore"):
            S = 1.0 / np.cosh((self.n - 1.0) * (d - self.d_y) / (self.d_p - self.d_y))
        a = np.sqrt(np.clip((2.0 - S) * self.R_star * d, 0.0, None))
        plastic = math.pi * self.p0 * a**self.n / self.a_p ** (self.n - 2.0)
        blend = np.minimum(F_H, S * F_H + (1.0 - S) * plastic)
        return np.where(d > self.d_y, blend, F_H)

    def loading_stiffness(self, d, rel_step=1e-7):
        """dF_L/dd by central difference (the plastic slope of the virgin curve)."""
        d = np.asarray(d, dtype=float)
        h = rel_step * d
        return (self.loading(d + h) - self.loading(d - h)) / (2.0 * h)

    # --- unloading / reloading ---------------------------------------------------------------
    def unloading_state(self, d_max):
        """(F_max, d_R, Rbar) of a contact whose largest overlap so far is d_max."""
        d_max = np.asarray(d_max, dtype=float)
        F_max = self.loading(d_max)
        plastic = d_max > self.d_y
        with np.errstate(divide="ignore", invalid="ignore"):
            d_R = np.where(plastic, d_max * (1.0 - F_max / self.hertz(d_max)), 0.0)
            Rbar = np.where(plastic, 9.0 * F_max**2 / (16.0 * self.E_star**2 * (d_max - d_R) ** 3),
                            self.R_star)
        return F_max, d_R, Rbar

    def unloading(self, d, d_max):
        """F_U(d) on the elastic branch below d_max (zero below the residual overlap d_R)."""
        d = np.asarray(d, dtype=float)
        _, d_R, Rbar = self.unloading_state(d_max)
        gap = np.clip(d - d_R, 0.0, None)
        return 4.0 / 3.0 * self.E_star * np.sqrt(Rbar) * gap**1.5

    # --- energies ----------------------------------------------------------------------------
    def loading_work(self, d_max: float) -> float:
        """Integral of F_L from 0 to d_max, by adaptive quadrature (an independent route to E_p)."""
        if d_max <= self.d_y:
            return 0.4 * float(self.hertz(d_max)) * d_max
        plastic_part, _ = integrate.quad(lambda x: float(self.loading(x)), self.d_y, d_max,
                                         epsabs=0.0, epsrel=1e-12, limit=200)
        return 0.4 * self.F_y * self.d_y + plastic_part

    def plastic_energy(self, d_max: float) -> float:
        """E_p(d_max) = int_0^d_max F_L - int_d_R^d_max F_U; the second integral is 2/5 F_max (d_max - d_R)."""
        F_max, d_R, _ = self.unloading_state(d_max)
        return self.loading_work(d_max) - 0.4 * float(F_max) * (d_max - float(d_R))

    def elastic_energy(self, d, d_max):
        """Energy stored in the contact at overlap d <= d_max: 2/5 F_U(d) (d - d_R)."""
        _, d_R, _ = self.unloading_state(d_max)
        return 0.4 * self.unloading(d, d_max) * np.clip(np.asarray(d) - d_R, 0.0, None)

    # --- a whole history ---------------------------------------------------------------------
    def force(self, d_history, elastic: bool = False):
        """Normal force along a sequence of overlaps, as the plugin computes it step by step:
        virgin loading past d_max, F_U below it; the contact (and its history) ends when d <= 0."""
        d = np.asarray(d_history, dtype=float)
        if elastic:
            return self.hertz(d)
        in_contact = d > 0
        # each run of contact is a new contact with a fresh history
        contact_id = np.cumsum(~in_contact)
        d_max = np.zeros_like(d)
        for cid in np.unique(contact_id[in_contact]):
            idx = np.flatnonzero(in_contact & (contact_id == cid))
            d_max[idx] = np.maximum.accumulate(d[idx])
        loading = in_contact & (d >= d_max)
        F = np.zeros_like(d)
        F[loading] = self.loading(d[loading])
        unloading = in_contact & ~loading
        F[unloading] = self.unloading(d[unloading], d_max[unloading])
        return F


def pair_types(material: Material | None = None, d_small: float = 0.02, d_big: float = 0.04):
    """The five contact types of the study's channel, as {name: Pair}."""
    material = material or Material.named()
    r, R = d_small / 2.0, d_big / 2.0
    return {
        "small-small": Pair.of(material, r, r),
        "small-big": Pair.of(material, r, R),
        "big-big": Pair.of(material, R, R),
        "small-wall": Pair.of(material, r),
        "big-wall": Pair.of(material, R),
    }
