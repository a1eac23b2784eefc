"""The reader of one run directory: what the run asked (params.json), what it reported
(summary.json), what it recorded (series.npz), and the records as frames to look at: the granules
at each record and, at the records where the run kept the contact network (every tenth,
yade_scripts/impact.py), its contacts with their normal forces, yielded flags and end points
(and the state's network.npz for the top wall, when it is there). Plain numpy; what is measured
from these is in measures.py.

Ids are YADE body ids: the walls 0-3 (left = the piston, right, bottom, top; yade_scripts/scene.py),
the granules from 4 in the order of the series' columns, so that a contact's id1 and id2 name
the granules of the frames. SI units throughout.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from protocol.study import BOTTOM, FIRST_GRANULE, LEFT, RIGHT, TOP

#: unit normals of the walls' faces, pointing into the channel: a wall pushes a granule along it
WALL_NORMALS = {LEFT: (1.0, 0.0), RIGHT: (-1.0, 0.0), BOTTOM: (0.0, 1.0), TOP: (0.0, -1.0)}


@dataclass(frozen=True)
class Contacts:
    """The contacts of one record: body ids, normal force F (N, > 0 pushes apart), yielded."""

    id1: np.ndarray
    id2: np.ndarray
    F: np.ndarray
    yielded: np.ndarray

    @property
    def wall(self) -> np.ndarray:
        """True for a granule-wall contact."""
        return (self.id1 < FIRST_GRANULE) | (self.id2 < FIRST_GRANULE)


class Series(Mapping):
    """The arrays of series.npz by name, each read when first asked for (a summary row reads 45% of
    a run's bytes: not y, vy or the contact snapshots); a missing one is named with its file."""

    def __init__(self, path: Path):
        self.path = path
        with np.load(path) as arrays:
            self._names = tuple(arrays.files)
        self._read: dict[str, np.ndarray] = {}

    def __getitem__(self, key):
        if key not in self._read:
            if key not in self._names:
                raise KeyError(f"{self.path}: no array {key!r}")
            with np.load(self.path) as arrays:
                self._read[key] = arrays[key]
        return self._read[key]

    def __iter__(self):
        return iter(self._names)

    def __len__(self):
        return len(self._names)


def _read_json(path: Path) -> dict:
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: not a finished run")
    return json.loads(path.read_text())


@dataclass(eq=False)  # one reader is one object: measures.py memoises by it
class RunDirectory:
    """One run directory read lazily: each file once, when first asked for."""

    directory: Path

    def __post_init__(self):
        self.directory = Path(self.directory)

    @cached_property
    def params(self) -> dict:
        """What the run asked: impact, law, state (the jam's parameters), state_dir, request."""
        return _read_json(self.directory / "params.json")

    @cached_property
    def summary(self) -> dict:
        """What the run reported at its end (yade_scripts/impact.py)."""
        return _read_json(self.directory / "summary.json")

    @cached_property
    def series(self) -> Series:
        """The arrays of series.npz, each read once, when first asked for."""
        return Series(self.directory / "series.npz")

    @property
    def key(self) -> str:
        return self.directory.name

    @property
    def u_p(self) -> float:
        return float(self.params["impact"]["u_p"])

    @property
    def width(self) -> float:
        """The channel's nominal width (m), as the jam asked it (walls gives the jammed one)."""
        return float(self.params["state"]["channel"]["width"])

    @property
    def depth(self) -> float:
        """The stresses' out-of-plane thickness, the big diameter (protocol.params.Channel.stress_depth)."""
        return float(self.params["state"]["channel"]["d_big"])

    @property
    def x_piston0(self) -> float:
        """The piston's face at impact (m)."""
        return float(self.series["x_piston"][0])

    @property
    def t(self) -> np.ndarray:
        """Time of each record since impact (s)."""
        return self.series["t"]

    @property
    def frames(self) -> int:
        return len(self.t)

    @property
    def radius(self) -> np.ndarray:
        return self.series["radius"]

    @property
    def mass(self) -> np.ndarray:
        return self.series["mass"]

    @property
    def ids(self) -> np.ndarray:
        return np.arange(len(self.radius)) + FIRST_GRANULE

    def position(self, frame: int) -> np.ndarray:
        """(n, 2) granule centres (m)."""
        return np.column_stack([self.series["x"][frame], self.series["y"][frame]])

    def velocity(self, frame: int) -> np.ndarray:
        """(n, 2) granule velocities (m/s)."""
        return np.column_stack([self.series["vx"][frame], self.series["vy"][frame]])

    def kinetic_energy(self, frame: int) -> np.ndarray:
        """(n,) translational kinetic energy of each granule (J); granules do not rotate."""
        v = self.velocity(frame)
        return 0.5 * self.mass * np.sum(v * v, axis=1)

    @property
    def state_dir(self) -> Path:
        """The jammed state the run started from, as params.json names it (the impact records it)."""
        if "state_dir" not in self.params:
            raise KeyError(f"{self.directory / 'params.json'}: no key 'state_dir' (the run's jammed state)")
        return Path(self.params["state_dir"])

    @cached_property
    def channel_width(self) -> float:
        """The jammed channel's width (m) between the bottom and top walls' faces of the run's state:
        the width P0 is measured over and the piston's, about 0.3% below the nominal `width` (the
        hydrostatic jam moves the top wall; series.npz holds no y of a wall)."""
        return jammed_size(self.state_dir)[1]

    @cached_property
    def walls(self) -> tuple[float, float, float, float]:
        """(x of the piston at impact, x of the right wall, y of the bottom, y of the top) in m."""
        return self.x_piston0, float(self.series["x_right"]), 0.0, self.channel_width

    def x_piston(self, frame: int) -> float:
        return float(self.series["x_piston"][frame])

    @cached_property
    def contact_frames(self) -> np.ndarray:
        """The records that kept their contacts (sorted)."""
        return np.unique(self.series["snapshot_frame"]).astype(int)

    @cached_property
    def _snapshot_slices(self) -> dict[int, slice]:
        """Each contact frame's rows in the snapshot arrays (written frame after frame)."""
        frame = self.series["snapshot_frame"].astype(int)
        if len(frame) == 0:
            return {}
        starts = np.flatnonzero(np.r_[True, frame[1:] != frame[:-1]])
        ends = np.r_[starts[1:], len(frame)]
        return {int(frame[a]): slice(a, b) for a, b in zip(starts, ends)}

    def contacts(self, frame: int) -> Contacts | None:
        """The contacts recorded at `frame`, None where the run kept none."""
        rows = self._snapshot_slices.get(int(frame))
        if rows is None:
            return None
        s = self.series
        return Contacts(s["snapshot_id1"][rows].astype(int), s["snapshot_id2"][rows].astype(int),
                        s["snapshot_F"][rows].astype(float), s["snapshot_yielded"][rows].astype(bool))

    def latest_contact_frame(self, frame: int) -> int | None:
        """The last record at or before `frame` that kept its contacts."""
        k = np.searchsorted(self.contact_frames, frame, side="right") - 1
        return int(self.contact_frames[k]) if k >= 0 else None

    def contact_ends(self, frame: int, contacts: Contacts) -> tuple[np.ndarray, np.ndarray]:
        """(start, end) points (n_contacts, 2) of each contact at the granules' positions of `frame`:
        centre to centre between granules; from a granule's centre to its surface point facing the
        wall for a wall contact (the contact point, up to half the overlap)."""
        pos = self.position(frame)
        wall_first = contacts.id1 < FIRST_GRANULE
        granule = np.where(wall_first, contacts.id2, contacts.id1) - FIRST_GRANULE
        other = np.where(wall_first, contacts.id1, contacts.id2)
        start = pos[granule]
        end = np.empty_like(start)
        is_wall = contacts.wall
        end[~is_wall] = pos[other[~is_wall] - FIRST_GRANULE]
        for wall, normal in WALL_NORMALS.items():
            on = is_wall & (other == wall)
            end[on] = start[on] - self.radius[granule[on], None] * np.asarray(normal)
        return start, end

    def net_contact_force(self, frame: int) -> np.ndarray | None:
        """(n, 2) sum of the contact forces on each granule (N) at a record that kept its contacts,
        None elsewhere. The contacts are frictionless, so each force is F along the line of centres
        (the wall's normal for a wall contact) and the sum is the whole force on the granule."""
        contacts = self.contacts(frame)
        if contacts is None:
            return None
        start, end = self.contact_ends(frame, contacts)
        wall_first = contacts.id1 < FIRST_GRANULE
        granule = np.where(wall_first, contacts.id2, contacts.id1) - FIRST_GRANULE
        # the push on `granule` points from the other body towards it
        direction = start - end
        direction /= np.linalg.norm(direction, axis=1)[:, None]
        push = contacts.F[:, None] * direction
        force = np.zeros((len(self.radius), 2))
        np.add.at(force, granule, push)
        between = ~contacts.wall
        np.add.at(force, contacts.id2[between] - FIRST_GRANULE, -push[between])
        return force


def jammed_size(state_dir) -> tuple[float, float]:
    """(length, width) of a jammed channel between its walls' faces (m), the area P0 is measured over:
    from the state's network.npz, whose `faces` (x_left, x_right, y_bottom, y_top) yade_scripts/jam.py
    records as it saves the state. The impact moves the piston only, so the run's width is the state's."""
    path = Path(state_dir) / "network.npz"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file (the jammed state whose walls' faces give the channel's size)")
    with np.load(path) as network:
        if "faces" not in network.files:
            raise KeyError(f"{path}: no key 'faces' (the walls' faces of the jammed state)")
        x_left, x_right, y_bottom, y_top = map(float, network["faces"])
    return x_right - x_left, y_top - y_bottom
