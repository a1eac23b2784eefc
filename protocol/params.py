"""Parameters of a jammed state and of an impact, with their validation and their keys.

Plain Python (no YADE): the campaigns compute the same keys and refuse bad input before any work.
A key spells the parameters, e.g. `P0=102kPa~law=brake~seed=1~N=1375~W=0.4m~L=4m~jam=hydrostatic` for a state and
`...~u_p=70mps~dt=1e-07` for a run (a material other than brass 260 adds `~mat=NAME` to the state's);
it names the directory, the make target and the summary row.
"""

import dataclasses
import hashlib
import json
import math

import numpy

from contact_law import DEFAULT_MATERIAL, Material
from protocol import study

LAWS = ("hertz", "brake")
#: How the elastic packing is jammed (yade_scripts/packing.py, docs/jamming.md); the first is the default.
JAM_METHODS = ("hydrostatic", "isotropic", "segmented")


@dataclasses.dataclass(frozen=True)
class Channel:
    """The channel and its granules: sizes in m, the number of granules, the fraction of them that
    are big (by number) and the seed of the random fill."""

    width: float = 0.4
    length: float = 4.0
    d_small: float = 0.02
    d_big: float = 0.04
    n_granules: int = 1375
    big_fraction: float = 2.0 / 3.0
    seed: int = 1

    def __post_init__(self):
        if not (self.d_small > 0 and self.d_big >= self.d_small):
            raise ValueError(f"need 0 < d_small <= d_big, got {self.d_small}, {self.d_big} m")
        if self.width < 2 * self.d_big or self.length < 2 * self.d_big:
            raise ValueError(f"channel {self.length} x {self.width} m is too small for granules of "
                             f"{self.d_big} m (needs at least two diameters each way)")
        if not (self.n_granules >= 2 and 0.0 <= self.big_fraction <= 1.0):
            raise ValueError(f"need n_granules >= 2 and big_fraction in [0, 1], got "
                             f"{self.n_granules}, {self.big_fraction}")
        if self.area_fraction > 0.86:
            raise ValueError(f"{self.n_granules} granules fill {self.area_fraction:.3f} of the "
                             f"channel, past jamming (~0.84): use fewer granules or a larger channel")

    @property
    def n_big(self) -> int:
        return int(round(self.n_granules * self.big_fraction))

    def radii(self) -> numpy.ndarray:
        """Radii, big ones first."""
        n_big = self.n_big
        return numpy.concatenate([numpy.full(n_big, self.d_big / 2), numpy.full(self.n_granules - n_big, self.d_small / 2)])

    @property
    def area_fraction(self) -> float:
        return float(numpy.sum(math.pi * self.radii() ** 2) / (self.width * self.length))

    @property
    def stress_depth(self) -> float:
        """The out-of-plane thickness that turns a wall force into a stress: the big diameter
        (docs/model.md section 3.2), so that P0 D is a force per unit of wall length."""
        return self.d_big

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)



DEFAULT_CHANNEL = Channel()
#: ImpactParams fields that runs take as options (run.py, campaign files).
IMPACT_OPTIONS = ("dt", "dt_safety", "record_interval", "t_max", "far_zone", "overlap_limit", "free_rotations", "step")
#: How an impact steps: "arrays", the whole step on flat arrays (yade_scripts/ArrayStep.hpp); "yade",
#: YADE's engines (collider, interaction loop, integrator), which the adaptive step and free
#: rotations need. The two agree to round-off (docs/speed-accuracy.md).
STEPS = ("arrays", "yade")
#: Largest piston speed for which the law is meaningful (overlaps below a quarter diameter).
U_P_MAX = study.FASTEST_U_P


@dataclasses.dataclass(frozen=True)
class JamParams:
    P0: float  # Pa
    law: str = "brake"
    channel: Channel = DEFAULT_CHANNEL
    # J, kinetic energy at rest: at 1e-8 J a Brake state kept granules at 1e-5 m/s, above the lowest
    # threshold of a 0.001 m/s piston (6.25e-6 m/s); at 1e-13 J the fastest is about 2e-7 m/s
    ke_max: float = 1e-13
    damping: float = 0.7  # NewtonIntegrator (non-viscous) damping while relaxing
    P_tol: float = 0.02  # relative tolerance on the elastic state's P0 measured in YADE
    method: str = JAM_METHODS[0]  # how the elastic packing is jammed (protocol.params.JAM_METHODS)
    material: str = DEFAULT_MATERIAL  # of the granules and the walls: a file of contact_law/materials

    def __post_init__(self):
        if not (isinstance(self.P0, (int, float)) and math.isfinite(self.P0) and self.P0 > 0):
            raise ValueError(f"P0 must be a positive pressure in Pa, got {self.P0!r}")
        if self.law not in LAWS:
            raise ValueError(f"unknown law {self.law!r}: choose one of {', '.join(LAWS)}")
        if self.method not in JAM_METHODS:
            raise ValueError(f"unknown jamming method {self.method!r}: choose one of {', '.join(JAM_METHODS)}")
        Material.named(self.material)  # an unknown name or an invalid file is refused before any work

    @property
    def key(self) -> str:
        ch = self.channel
        key = (f"P0={self.P0 / 1e3:g}kPa~law={self.law}~seed={ch.seed}~N={ch.n_granules}"
               f"~W={ch.width:g}m~L={ch.length:g}m~jam={self.method}")
        rest = {k: v for k, v in dataclasses.asdict(ch).items()
                if k not in ("seed", "n_granules", "width", "length")}
        if rest != {k: getattr(DEFAULT_CHANNEL, k) for k in rest}:
            key += "~ch=" + hashlib.sha256(json.dumps(rest, sort_keys=True).encode()).hexdigest()[:8]
        if self.material != DEFAULT_MATERIAL:  # so that every key of the study's brass stays what it was
            key += f"~mat={self.material}"
        return key

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclasses.dataclass(frozen=True)
class ImpactParams:
    u_p: float  # m/s
    dt: float = study.DT  # s; with dt_safety > 0, the first step only
    # > 0: the step is set every step by YADE's GlobalStiffnessTimeStepper with this safety coefficient
    dt_safety: float = 0.0
    record_interval: float = study.RECORD_INTERVAL  # s
    t_max: float = 0.05  # s
    far_zone: float = 0.2  # m, the run stops when the front gets this close to the right wall
    energy_tol: float = 0.05  # relative imbalance of W = dKE + dU + dE_p that counts as a blow-up
    overlap_limit: float = study.OVERLAP_LIMIT  # largest overlap / contact diameter before the run is stopped
    free_rotations: bool = False  # let the granules rotate about z (frictionless: changes no force)
    step: str = "arrays"  # STEPS

    def __post_init__(self):
        if not (math.isfinite(self.u_p) and 0 < self.u_p <= U_P_MAX):
            raise ValueError(f"u_p must be in (0, {U_P_MAX:g}] m/s (the law is meaningful while "
                             f"overlaps stay below a quarter diameter), got {self.u_p!r}")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be a positive time step in s, got {self.dt!r}")
        if not 0 < self.overlap_limit <= 1:
            raise ValueError(f"overlap_limit must be in (0, 1] (a fraction of a diameter), got {self.overlap_limit!r}")
        if not 0 <= self.dt_safety < 1:
            raise ValueError(f"dt_safety must be in [0, 1) (0: fixed step), got {self.dt_safety!r}")
        if not (self.record_interval >= self.dt and self.t_max > self.dt):
            raise ValueError("need record_interval >= dt and t_max > dt")
        if self.step not in STEPS:
            raise ValueError(f"step must be one of {', '.join(STEPS)}, got {self.step!r}")
        if self.step == "arrays" and (self.dt_safety > 0 or self.free_rotations):
            raise ValueError('step = "arrays" keeps dt fixed and the granules from spinning: set step = "yade" '
                             'for dt_safety or free_rotations')

    def key(self, state_key: str) -> str:
        """The state's key, u_p and the step, then the options that differ from their defaults:
        spelled out for the recording, the rotations and the step, as a short hash for the others (t_max,
        far_zone, overlap_limit, ...), so that every option that changes a number changes the key."""
        step = f"dt=auto{self.dt_safety:g}" if self.dt_safety > 0 else f"dt={self.dt:g}"
        key = f"{state_key}~u_p={self.u_p:g}mps~{step}"
        if self.record_interval != ImpactParams.record_interval:
            key += f"~rec={self.record_interval:g}"
        if self.free_rotations:
            key += "~rot=free"
        if self.step != ImpactParams.step:
            key += f"~step={self.step}"
        spelled = ("u_p", "dt", "dt_safety", "record_interval", "free_rotations", "step")
        rest = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if f.name not in spelled and getattr(self, f.name) != f.default}
        if rest:
            key += "~opt=" + hashlib.sha256(json.dumps(rest, sort_keys=True).encode()).hexdigest()[:8]
        return key

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)
