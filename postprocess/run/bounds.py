"""Wave-speed bounds from the contact network (docs/model.md section 4).

Liao-Chan stiffness of a packing: C_xxxx = 1/V sum_p sum_c K l^2/2 n_x^4 over the contacts c of each
granule p (l the centre distance, n the contact normal); with rho_avg the mass over the same V,
c^2 = C_xxxx / rho_avg = sum_p sum_c K l^2 n_x^4 / 2 / M. Each contact appears once for each of its
two granules, so c^2 = sum_contacts K l^2 n_x^4 / M. With K = K_max it bounds the front speed; with
each contact's stiffness at confinement it predicts the sound speed.
"""

from __future__ import annotations

import math

import numpy as np

from contact_law import Pair
from protocol.study import FIRST_GRANULE


def liao_chan_speed(K, l, n_x, total_mass):
    """c = sqrt(sum_contacts K l^2 n_x^4 / M) for granule-granule contacts (m/s)."""
    K, l, n_x = (np.asarray(a, dtype=float) for a in (K, l, n_x))
    return math.sqrt(np.sum(K * l**2 * n_x**4) / total_mass)


def chain_speed_1d(K, D, density):
    """V_max,1D = sqrt(6 K / (pi D rho)) of a chain of equal spheres of diameter D."""
    return math.sqrt(6.0 * K / (math.pi * D * density))


def k_max(pair: Pair, d=None):
    """Slope of the virgin curve deep in full plastic flow, where F_L ~ d^(n/2) is nearly linear;
    evaluated at d (default 10 d_p). For the elastic law use pair.hertz_stiffness instead."""
    d = 10 * pair.d_p if d is None else d
    return float(pair.loading_stiffness(d))


def network_speeds(network, material, first_granule=FIRST_GRANULE):
    """(sound speed, upper bound) of a jammed state's contact network (states/KEY/network.npz):
    Liao-Chan with each contact's stiffness at confinement (BrakePhys.kn: the elastic, unloading
    stiffness), and with K_max of each contact's pair type."""
    n = dict(network)
    id1, id2 = n["contact_id1"].astype(int), n["contact_id2"].astype(int)
    between = (id1 >= first_granule) & (id2 >= first_granule)
    i, j = id1[between] - first_granule, id2[between] - first_granule
    r = n["radius"]
    l = r[i] + r[j] - n["contact_d"][between]
    n_x = n["contact_nx"][between]
    M = float(np.sum(n["mass"]))
    c_sound = liao_chan_speed(n["contact_kn"][between], l, n_x, M)
    # K_max of each pair of radii once (a bidisperse packing has three, over thousands of contacts)
    radii, pair_of = np.unique(np.stack([r[i], r[j]], axis=1), axis=0, return_inverse=True)
    K_max = np.array([k_max(Pair.of(material, a, b)) for a, b in radii])[pair_of.reshape(-1)]
    return c_sound, liao_chan_speed(K_max, l, n_x, M)
