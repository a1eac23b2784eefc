"""The granules of the channel and their jamming by energy minimisation (numpy, no YADE needed).

A frictionless elastic packing at rest is a minimum of its Hertz energy, so the jammed state
(docs/model.md section 3.3) is found by minimising U = sum 2/5 k d^(5/2) over the granule positions (L-BFGS, exact
gradient) inside the channel, while the top and left walls are moved inward until the wall stress
gives P0. This replaces hundreds of thousands of damped time steps; YADE then takes the packing,
relaxes it under damping and measures P0 itself from the wall forces (yade_scripts/jam.py).

Coordinates: x along the channel, from the left wall (the piston) at x_left to the right wall at
x = length; y across, from the bottom wall at y = 0 to the top wall at y_top. SI units.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize
from scipy.spatial import cKDTree

from contact_law import Material
from protocol.params import JAM_METHODS, Channel

@dataclass
class Packing:
    """Granule centres (n, 2), radii (n,), and the wall positions x_left, x_right, y_top (y_bottom = 0)."""

    xy: np.ndarray
    radii: np.ndarray
    x_left: float
    x_right: float
    y_top: float

    @property
    def length(self) -> float:
        return self.x_right - self.x_left

    @property
    def depth(self) -> float:
        """The out-of-plane thickness of the stresses: the big diameter (Channel.stress_depth)."""
        return float(2 * self.radii.max())

    @property
    def area_fraction(self) -> float:
        return float(np.sum(math.pi * self.radii**2) / (self.length * self.y_top))

    def scaled(self, lam_x: float, lam_y: float | None = None) -> "Packing":
        """Left wall moved by the factor lam_x of the length, top wall by lam_y (default lam_x) of
        the width (< 1 compresses), granules carried affinely about the fixed bottom-right corner."""
        lam_y = lam_x if lam_y is None else lam_y
        xy = self.xy.copy()
        xy[:, 0] = self.x_right - lam_x * (self.x_right - xy[:, 0])
        xy[:, 1] *= lam_y
        return Packing(xy, self.radii, self.x_right - lam_x * self.length, self.x_right, lam_y * self.y_top)


def random_fill(channel: Channel, margin: float = 1.0) -> Packing:
    """Granules at random, without overlap, in the channel: random sequential placement in a box
    enlarged until placement is easy, then an affine squeeze into the channel (overlaps there are
    removed by the first minimisation)."""
    rng = np.random.default_rng(channel.seed)
    radii = rng.permutation(channel.radii())
    # random sequential addition stalls near A_f 0.5 in 2D; place at 0.45 and squeeze
    stretch = math.sqrt(max(1.0, channel.area_fraction / 0.45)) * margin
    L, W = channel.length * stretch, channel.width * stretch
    order = np.argsort(-radii)  # big first: they are the hard ones to place
    cell = 2 * radii.max()
    nx, ny = int(L // cell) + 1, int(W // cell) + 1
    grid: dict[tuple[int, int], list[int]] = {}
    xy = np.zeros((len(radii), 2))
    for i in order:
        r = radii[i]
        for _attempt in range(100000):
            p = np.array([rng.uniform(r, L - r), rng.uniform(r, W - r)])
            cx, cy = int(p[0] // cell), int(p[1] // cell)
            ok = True
            for gx in range(max(cx - 1, 0), min(cx + 2, nx)):
                for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                    for j in grid.get((gx, gy), ()):
                        if np.sum((xy[j] - p) ** 2) < (r + radii[j]) ** 2:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if ok:
                xy[i] = p
                grid.setdefault((cx, cy), []).append(i)
                break
        else:  # pragma: no cover - only for absurd parameters, refused by Channel already
            raise RuntimeError("random fill failed to place a granule")
    xy[:, 0] *= channel.length / L
    xy[:, 1] *= channel.width / W
    return Packing(xy, radii, 0.0, channel.length, channel.width)


class HertzEnergy:
    """Hertz energy of a packing and its gradient, granule-granule and granule-wall (flat: R* = R)."""

    def __init__(self, radii: np.ndarray, material: Material):
        self.radii = radii
        self.E_star = material.E_star
        self.k_wall = 4.0 / 3.0 * self.E_star * np.sqrt(radii)
        self.pairs = np.zeros((0, 2), dtype=int)

    def update_pairs(self, xy: np.ndarray, skin: float):
        """Candidate pairs: centres closer than R_i + R_j + skin."""
        tree = cKDTree(xy)
        cand = tree.query_pairs(2 * self.radii.max() + skin, output_type="ndarray")
        i, j = cand[:, 0], cand[:, 1]
        close = np.linalg.norm(xy[i] - xy[j], axis=1) < self.radii[i] + self.radii[j] + skin
        self.pairs = cand[close]
        r_i, r_j = self.radii[self.pairs[:, 0]], self.radii[self.pairs[:, 1]]
        self.k_pair = 4.0 / 3.0 * self.E_star * np.sqrt(r_i * r_j / (r_i + r_j))
        self.reference_xy = xy.copy()
        self.skin = skin

    def pair_overlaps(self, xy):
        i, j = self.pairs[:, 0], self.pairs[:, 1]
        r = xy[j] - xy[i]
        dist = np.linalg.norm(r, axis=1)
        return i, j, r, dist, self.radii[i] + self.radii[j] - dist

    def wall_overlaps(self, xy, walls):
        """Overlaps (n, 4) with the left, right, bottom and top walls."""
        x_left, x_right, y_top = walls
        R = self.radii
        return np.stack([R - (xy[:, 0] - x_left), R - (x_right - xy[:, 0]), R - xy[:, 1],
                         R - (y_top - xy[:, 1])], axis=1)

    def energy_and_gradient(self, flat, walls):
        xy = flat.reshape(-1, 2)
        if np.abs(xy - self.reference_xy).max() > self.skin / 2:
            # a granule may have reached one that is not a candidate yet: the list stays exact
            # because every pair it adds is still apart
            self.update_pairs(xy, self.skin)
        grad = np.zeros_like(xy)
        i, j, r, dist, d = self.pair_overlaps(xy)
        on = d > 0
        d_on = d[on]
        F = self.k_pair[on] * d_on**1.5
        U = 0.4 * np.sum(F * d_on)
        push = (F / dist[on])[:, None] * r[on]
        np.add.at(grad, i[on], push)
        np.subtract.at(grad, j[on], push)
        dw = self.wall_overlaps(xy, walls)
        dw_on = np.clip(dw, 0.0, None)
        Fw = self.k_wall[:, None] * dw_on**1.5
        U += 0.4 * np.sum(Fw * dw_on)
        # d(overlap)/dx: left -1, right +1; d/dy: bottom -1, top +1
        grad[:, 0] += -Fw[:, 0] + Fw[:, 1]
        grad[:, 1] += -Fw[:, 2] + Fw[:, 3]
        return U, grad.ravel()

    def wall_forces(self, xy, walls):
        """Total normal force on the left, right, bottom and top walls (N, compressive > 0)."""
        dw = np.clip(self.wall_overlaps(xy, walls), 0.0, None)
        return (self.k_wall[:, None] * dw**1.5).sum(axis=0)

    def contact_count(self, xy, walls):
        *_, d = self.pair_overlaps(xy)
        return int(np.sum(d > 0)), int(np.sum(self.wall_overlaps(xy, walls) > 0))


def minimise(packing: Packing, energy: HertzEnergy, force_tol: float = 1e-6, max_iter: int = 200000):
    """Move the granules to the nearest minimum of the Hertz energy at fixed walls (in place), by
    scipy's L-BFGS-B on numpy's energy (the isotropic method). Stops when no granule carries a net
    force above force_tol (N). Returns (largest net force, energy evaluations)."""
    walls = (packing.x_left, packing.x_right, packing.y_top)
    energy.update_pairs(packing.xy, skin=0.2 * packing.radii.min())
    result = optimize.minimize(energy.energy_and_gradient, packing.xy.ravel(), args=(walls,),
                               jac=True, method="L-BFGS-B",
                               options={"maxiter": max_iter, "maxfun": 2 * max_iter,
                                        "gtol": force_tol, "ftol": 0.0, "maxcor": 30})
    packing.xy = result.x.reshape(-1, 2)
    _, grad = energy.energy_and_gradient(result.x, walls)
    return float(np.abs(grad).max()), int(result.nfev)


#: Correction pairs the compiled L-BFGS keeps: of 6, 8, 10, 14, 20 and 40 on two fills at 25 and
#: 350 kPa, 10 took the least CPU time (2.9-3.8 s; each pair costs four passes over the unknowns).
LBFGS_MEMORY = 10


def minimise_compiled(packing: Packing, energy: HertzEnergy, force_tol: float, P_box: float = 0.0,
                      max_iter: int = 200000):
    """As minimise, by the compiled L-BFGS of yade_scripts/minimiser.py; with P_box > 0 the left and
    top walls move too, until each wall pair carries P_box (Pa; the enthalpy's minimum). Returns
    (largest net force on a granule or a wall, energy evaluations)."""
    from yade_scripts import minimiser  # numba compiles (or loads its cache) on first use
    xy = np.ascontiguousarray(packing.xy, dtype=float)
    L, W, _, evals, residual = minimiser.lbfgs(
        xy, np.ascontiguousarray(packing.radii, dtype=float), energy.E_star, packing.x_left,
        packing.x_right, packing.y_top, P_box, packing.depth, force_tol, max_iter, LBFGS_MEMORY)
    packing.xy, packing.x_left, packing.y_top = xy, packing.x_right - L, W
    return float(residual), int(evals)


def stress_from_wall_forces(F, length: float, width: float, depth: float):
    """(P0, sigma_xx, sigma_yy) from the normal forces on the left, right, bottom and top walls
    (compressive > 0), docs/model.md section 3: each wall pair's mean force over its face, depth the
    out-of-plane thickness. The one rule for P0, used by the minimiser and by the YADE scene."""
    sigma_xx = 0.5 * (F[0] + F[1]) / (width * depth)
    sigma_yy = 0.5 * (F[2] + F[3]) / (length * depth)
    return 0.5 * (sigma_xx + sigma_yy), sigma_xx, sigma_yy


def pressure(packing: Packing, energy: HertzEnergy):
    """(P0, sigma_xx, sigma_yy) of a packing from its wall forces."""
    F = energy.wall_forces(packing.xy, (packing.x_left, packing.x_right, packing.y_top))
    return stress_from_wall_forces(F, packing.length, packing.y_top, packing.depth)


#: How a state is jammed (JamParams.method). hydrostatic: the compiled minimiser; after the fill is
#: relaxed at fixed walls, one minimisation of the enthalpy U + P0 D A with the left and top walls
#: free, so each wall pair reaches P0 by its own strain and the packing jams under equal stresses.
#: isotropic: scipy's minimiser; a search of one strain for both wall pairs until the mean stress is
#: P0, the stress ratio whatever the packing gives (the states made before December 2026; kept for
#: benchmarks/jamming.py and its comparison of the two).
#: The hydrostatic jam goes through jamming at this pressure (the study's lowest P0), then loads to P0:
#: the states of one fill share their path through jamming, so their P0-dependence is not mixed with
#: the protocol's (quenched straight to 350 kPa, a fill jams looser than at 102 kPa: A_f 0.8226 vs 0.8246).
JAM_THROUGH_P = 25e3  # Pa
#: The largest net force left on a granule or a wall, as a fraction of a typical contact force P0 D^2.
FORCE_TOLERANCE = 1e-7


def jam(packing: Packing, material: Material, P0: float, rel_tol: float = 0.005, log=print,
        method: str = "hydrostatic", through=None):
    """Jam packing to P0 (Pa) by method (JAM_METHODS); returns the jammed Packing and a report.
    through: for the hydrostatic method, a store of the path through jamming, which every P0 of one
    fill shares: through(compute) returns what compute() returns, from the store when it holds it
    (yade_scripts/jam.py keeps it beside the states)."""
    if not P0 > 0:
        raise ValueError(f"P0 must be > 0 Pa, got {P0}")
    if method not in JAM_METHODS:
        raise ValueError(f"unknown jamming method {method!r}: choose one of {', '.join(JAM_METHODS)}")
    energy = HertzEnergy(packing.radii, material)
    force_tol = FORCE_TOLERANCE * P0 * packing.depth**2
    jammer = {"hydrostatic": functools.partial(jam_hydrostatic, through=through), "isotropic": jam_isotropic,
              "segmented": functools.partial(jam_segmented, material=material)}[method]
    base, work = jammer(packing, energy, P0, force_tol, rel_tol, log)
    energy.update_pairs(base.xy, 0.2 * base.radii.min())
    P, sxx, syy = pressure(base, energy)
    n_pair, n_wall = energy.contact_count(base.xy, (base.x_left, base.x_right, base.y_top))
    return base, {"method": method, "P0": P, "sigma_xx": sxx, "sigma_yy": syy,
                  "area_fraction": base.area_fraction, "contacts": n_pair, "wall_contacts": n_wall,
                  **work, "length": base.length, "width": base.y_top}


def through_pressure(P0: float) -> float:
    """The pressure at which a fill goes through jamming on its way to P0 (Pa)."""
    return min(P0, JAM_THROUGH_P)


def jam_through(packing: Packing, energy: HertzEnergy, P_through: float):
    """The path through jamming, the same for every P0 at or above P_through: the fill relaxed at
    fixed walls (its overlaps from the squeeze removed), then the enthalpy minimised at P_through,
    both to the force tolerance of P_through. Returns (jammed Packing, residual force, evaluations)."""
    force_tol = FORCE_TOLERANCE * P_through * packing.depth**2
    evals = minimise_compiled(packing, energy, force_tol)[1]
    jammed = Packing(packing.xy.copy(), packing.radii, packing.x_left, packing.x_right, packing.y_top)
    residual, more = minimise_compiled(jammed, energy, force_tol, P_box=P_through)
    return jammed, residual, evals + more


def jam_hydrostatic(packing, energy, P0, force_tol, rel_tol, log, through=None):
    """The path through jamming (jam_through, from the store `through` when given), then the
    enthalpy minimised at P0. Returns the packing and the work done."""
    P_through = through_pressure(P0)
    compute = functools.partial(jam_through, packing, energy, P_through)
    jammed, residual, evals = through(compute) if through else compute()
    minimisations = 2
    if P0 > P_through:
        residual, more = minimise_compiled(jammed, energy, force_tol, P_box=P0)
        evals += more
        minimisations += 1
    accept(jammed, energy, P0, residual, force_tol, rel_tol, log)
    return jammed, {"residual_force": residual, "minimisations": minimisations, "evaluations": evals}


def accept(jammed, energy, P0, residual, force_tol, rel_tol, log):
    """The hydrostatic acceptance: the residual force at most force_tol, each wall pair at P0 within
    rel_tol; raises RuntimeError otherwise."""
    P, sxx, syy = pressure(jammed, energy)
    log(f"jam: A_f {jammed.area_fraction:.6f}  sigma_xx {sxx:.6g} Pa, sigma_yy {syy:.6g} Pa "
        f"(target {P0:.6g}), residual force {residual:.3g} N")
    if not (residual <= force_tol and abs(sxx / P0 - 1) <= rel_tol and abs(syy / P0 - 1) <= rel_tol):
        raise RuntimeError(f"the enthalpy minimisation stopped short of P0 = {P0} Pa (sigma_xx {sxx:.6g}, "
                           f"sigma_yy {syy:.6g} Pa, residual force {residual:.3g} N)")


#: Granules in a segment of the segmented method (about): the study's channel, jammed whole.
SEGMENT_GRANULES = 1375


def jam_segmented(packing, energy, P0, force_tol, rel_tol, log, material):
    """The hydrostatic method on segments of the channel: its fill cut across into about
    n / SEGMENT_GRANULES pieces of equal length, each jammed between walls of its own (at its own
    L and W), then put back end to end from the right wall, each piece's width brought to their mean
    by an affine strain, the walls between them gone, and the whole relaxed at P0 (the enthalpy,
    left and top walls free). The plain L-BFGS spends its iterations crossing jamming, and they
    grow with N: pieces of fixed size cost N / SEGMENT_GRANULES times one piece. A channel of one
    piece (the study's) is jammed by jam_hydrostatic alone: the same state bit for bit."""
    pieces = max(1, round(len(packing.radii) / SEGMENT_GRANULES))
    if pieces == 1:
        return jam_hydrostatic(packing, energy, P0, force_tol, rel_tol, log)
    cuts = packing.x_left + packing.length * np.arange(pieces + 1) / pieces
    cell = np.clip(np.searchsorted(cuts, packing.xy[:, 0], side="right") - 1, 0, pieces - 1)
    jammed, evals, minimisations = [], 0, 0
    for k in range(pieces):
        own = np.flatnonzero(cell == k)
        piece = Packing(packing.xy[own] - [cuts[k], 0.0], packing.radii[own], 0.0, cuts[k + 1] - cuts[k], packing.y_top)
        piece, work = jam_hydrostatic(piece, HertzEnergy(piece.radii, material), P0, force_tol, rel_tol, log)
        jammed.append((own, piece))
        evals += work["evaluations"]
        minimisations += work["minimisations"]
    width = float(np.mean([piece.y_top for _, piece in jammed]))
    xy, right = np.empty_like(packing.xy), packing.x_right
    for own, piece in reversed(jammed):  # from the right wall, which stays
        xy[own, 0] = piece.xy[:, 0] - piece.x_right + right
        xy[own, 1] = piece.xy[:, 1] * (width / piece.y_top)
        right -= piece.length
    whole = Packing(xy, packing.radii, right, packing.x_right, width)
    residual, more = minimise_compiled(whole, energy, force_tol, P_box=P0)
    accept(whole, energy, P0, residual, force_tol, rel_tol, log)
    return whole, {"residual_force": residual, "minimisations": minimisations + 1,
                   "evaluations": evals + more, "segments": pieces}


def jam_isotropic(packing, energy, P0, force_tol, rel_tol, log):
    """Compress (top and left walls inward, granules carried affinely, then relaxed at fixed walls)
    until the relaxed packing carries P0 within rel_tol. Returns the packing and the work done."""
    work = {"minimisations": 0, "evaluations": 0}

    def relaxed(p):
        residual, evals = minimise(p, energy, force_tol)
        work.update(residual_force=residual, minimisations=work["minimisations"] + 1,
                    evaluations=work["evaluations"] + evals)
        return pressure(p, energy)[0]

    base = packing
    P_base = relaxed(base)
    lam_hi, P_hi = None, None  # a compression of base that overshoots P0
    strain = 0.005  # search step: 0.5% strain goes from A_f ~0.81 to jamming in a few steps
    while P_base > P0 * (1 + rel_tol):  # a dense fill is jammed already: let the walls out first
        lam_hi, P_hi = 1 / 1.005, P_base
        base = base.scaled(1.005)
        P_base = relaxed(base)
        log(f"jam: A_f {base.area_fraction:.6f}  P {P_base:.5g} Pa (walls let out)")
    for _ in range(400):
        if abs(P_base / P0 - 1) <= rel_tol:
            break
        unjammed = P_base < 1e-6 * P0  # below that, overlaps are round-off of a loose packing
        if lam_hi is not None and 1 - lam_hi < 1e-9:
            # P jumps across the bracket: the overshooting state lies on another branch (jamming
            # depends on the path). Forget it and compress this base again, more gently.
            lam_hi, strain = None, 0.1 * strain
        if lam_hi is None:
            lam = 1 - (strain if unjammed else 0.1 * strain)
        elif unjammed:
            lam = 0.5 * (1 + lam_hi)  # P is zero up to jamming: bisect
        else:  # P^(2/3) is nearly linear in the strain for Hertz contacts: secant on it
            g_base, g_hi = P_base ** (2 / 3), P_hi ** (2 / 3)
            lam = 1 + (P0 ** (2 / 3) - g_base) * (lam_hi - 1) / (g_hi - g_base)
        trial = base.scaled(lam)
        P = relaxed(trial)
        log(f"jam: A_f {trial.area_fraction:.6f}  P {P:.5g} Pa (target {P0:.5g})")
        if P > P0 * (1 + rel_tol):
            lam_hi, P_hi = lam, P
        else:
            base, P_base = trial, P
            lam_hi = None if lam_hi is None else lam_hi / lam
    else:
        raise RuntimeError(f"jamming did not reach P0 = {P0} Pa within {rel_tol:.1%}")
    relaxed(base)
    return base, work
