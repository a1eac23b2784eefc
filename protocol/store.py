"""What a run or a state is on disk: where it lives, the request it records, when it is done, and the
code hashes, versions, atomic writes and locks that keep it honest. Plain Python (no YADE needed)."""

import contextlib
import errno
import functools
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import traceback
from pathlib import Path

from contact_law import Material, material_file

ROOT = Path(__file__).resolve().parents[1]
#: Where campaigns keep states/, runs/, results/ and build/campaigns/ (make's WORK; default: the clone).
WORK = Path(os.environ.get("SHOCK_WORKDIR", str(ROOT))).resolve()

#: Sources that decide what a jammed state is; a change to any of them invalidates cached states.
#: The material is not among them: a state records its own (material_record), which its done-ness
#: compares, so that a change to one material file rebuilds the states of that material only.
STATE_SOURCES = ("contact_law/Brake.cpp", "contact_law/Brake.hpp", "contact_law/brake_law.hpp",
                 "contact_law/brake.py", "yade_scripts/laws.py", "yade_scripts/packing.py", "yade_scripts/minimiser.py",
                 "yade_scripts/scene.py", "yade_scripts/jam.py", "protocol/params.py", "protocol/study.py",
                 "yade_scripts/ImpactProbe.cpp", "yade_scripts/ImpactProbe.hpp",  # the probe's critical step sets the relaxation's
                 "contact_law/NormalScGeom.cpp", "contact_law/NormalScGeom.hpp",  # the step's engines
                 "yade_scripts/SphereNewtonIntegrator.cpp", "yade_scripts/SphereNewtonIntegrator.hpp",
                 "yade_scripts/ArrayStep.cpp", "yade_scripts/ArrayStep.hpp")  # the relaxation's step
#: Sources that decide a fill's path through jamming (yade_scripts/jam.py keeps it for every P0).
THROUGH_SOURCES = ("yade_scripts/packing.py", "yade_scripts/minimiser.py", "yade_scripts/jam.py", "protocol/params.py")
#: Sources that decide what a run records (a change reruns campaign runs).
RUN_SOURCES = STATE_SOURCES + ("yade_scripts/impact.py", "protocol/rules.py", "yade_scripts/run.py")
PLUGIN_SOURCES = ("contact_law/Brake.cpp", "contact_law/Brake.hpp", "contact_law/brake_law.hpp",
                  "contact_law/materials/brass260.json",
                  "yade_scripts/ImpactProbe.cpp", "yade_scripts/ImpactProbe.hpp",
                  "contact_law/NormalScGeom.cpp", "contact_law/NormalScGeom.hpp",
                  "yade_scripts/SphereNewtonIntegrator.cpp", "yade_scripts/SphereNewtonIntegrator.hpp",
                  "yade_scripts/InteractionPrefetch.cpp", "yade_scripts/InteractionPrefetch.hpp",
                  "yade_scripts/ArrayStep.cpp", "yade_scripts/ArrayStep.hpp")


@functools.lru_cache(maxsize=None)
def sources_hash(paths: tuple[str, ...]) -> str:
    """Hash of the sources as this process first read them (the code it runs): read once, as a
    campaign's progress asks it for each of its runs (700 reads of 19 files cost 0.4 s a call)."""
    digest = hashlib.sha256()
    for rel in paths:
        digest.update(rel.encode())
        digest.update((ROOT / rel).read_bytes())
    return digest.hexdigest()[:16]


def file_sha256(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def git_revision() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def versions() -> dict:
    """YADE version (when inside YADE), plugin source hash and git revision, read once per process:
    the code it runs is what it loaded (and two git processes cost 9 ms a run)."""
    return dict(_versions())


@functools.lru_cache(maxsize=None)
def _versions() -> dict:
    try:
        from yade import config
        yade_version = config.version
    except ImportError:
        yade_version = None
    return {"yade": yade_version, "plugin": sources_hash(PLUGIN_SOURCES), "git": git_revision()}


#: The errors of a write that found no room: the file system full, or the user's quota used up.
NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


class DiskFull(OSError):
    """A write that found no room on its file system; its message is one line naming the file and
    the space that was left, e.g. "runs/KEY/series.npz: no space left on device (12 kB free on /work)".
    Nothing half-written is left behind (atomic_path removes its temporary file)."""

    def __init__(self, code: int, path, free: int, mount: str):
        super().__init__(code, os.strerror(code), str(path))
        self.free, self.mount = free, mount

    def __str__(self):
        return f"{_shown(self.filename)}: {self.strerror.lower()} ({_size(self.free)} free on {self.mount})"

    @classmethod
    def of(cls, error: OSError, path) -> "DiskFull":
        """The DiskFull of a failed write of `path` (the file, or the directory written to)."""
        return cls(error.errno, path, shutil.disk_usage(_existing(path)).free, _mount_point(path))


def no_space(error: BaseException) -> bool:
    return isinstance(error, OSError) and error.errno in NO_SPACE


def disk_full(error: OSError, where) -> DiskFull:
    """A no-space error as the DiskFull a command line prints as its one line: itself if it is
    one (atomic_path's), else of the file it names, else of `where` (the file or directory being
    written: a write to an open file names none)."""
    return error if isinstance(error, DiskFull) else DiskFull.of(error, error.filename or where)


def _existing(path) -> Path:
    """`path`, or its nearest existing parent (a file whose write failed may not exist)."""
    path = Path(path).absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _mount_point(path) -> str:
    path = _existing(path)
    while not os.path.ismount(path):
        path = path.parent
    return str(path)


def _shown(path) -> str:
    """A path as the user would type it: relative to the working directory when inside it."""
    path = Path(path).absolute()
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


def _size(n_bytes: int) -> str:
    """Bytes in decimal units: 0 -> '0 B', 12288 -> '12.3 kB', 1.5e9 -> '1.5 GB'."""
    value = float(n_bytes)
    for unit in ("B", "kB", "MB", "GB"):
        if value < 1000:
            return f"{value:.3g} {unit}"
        value /= 1000
    return f"{value:.3g} TB" if value < 1000 else f"{value:.0f} TB"


def _release_writers(error: BaseException):
    """Close the files the failed writer left open (numpy's savez leaves its zip file to the
    garbage collector) by clearing the finished frames of the error and of those it was raised
    while handling (savez_compressed fails again closing its member): their space is freed when
    the temporary file is removed, and their own close, which fails again on the full disk, is not
    reported as a second traceback after the one-line message."""
    previous = sys.unraisablehook

    def hook(unraisable):
        if not no_space(unraisable.exc_value):
            previous(unraisable)

    sys.unraisablehook = hook
    try:
        while error is not None:
            traceback.clear_frames(error.__traceback__)
            error = error.__cause__ or error.__context__
    finally:
        sys.unraisablehook = previous


@contextlib.contextmanager
def atomic_path(path):
    """A fresh temporary path beside `path` to write to; on success it replaces `path` with the
    umask's permissions (mkstemp alone gives 0600: collaborators could not read the results), on
    failure it is removed. The temporary name keeps the suffixes (.npz, .yade.gz) that writers
    such as numpy and O.save go by, and is unique, so two writers never share it. A write that
    finds no room (ENOSPC, EDQUOT: the OSError numpy's savez raises too) raises DiskFull naming
    `path` and the space left when it failed."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        extensions = "".join(s for s in path.suffixes if s[1:].isalpha())  # .json, .npz, .yade.gz
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name[:len(path.name) - len(extensions)] + ".",
                                   suffix=".tmp" + extensions)
        os.close(fd)
    except OSError as error:
        if no_space(error):
            raise DiskFull.of(error, path) from error
        raise
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException as error:
        if no_space(error) and not isinstance(error, DiskFull):
            full = DiskFull.of(error, path)  # the space left when the write failed
            _release_writers(error)
            _remove(tmp)
            raise full from error
        _remove(tmp)
        raise


def _remove(tmp):
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def atomic_write_text(path, text: str):
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())


def atomic_write_json(path, data):
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True, default=float) + "\n")


def material_record(name: str) -> dict:
    """What a state or a run records of the material it is made of, and what its done-ness compares:
    the name, the sha256 of its file and its values (SI), as read now."""
    path = material_file(name)
    return {"name": name, "sha256": file_sha256(path), "values": Material.from_file(path).as_dict()}


def recorded_material(record: dict | None) -> Material:
    """The material a state's manifest or a run's request records (material_record); a record
    made before materials were recorded is the study's brass 260, the only material then."""
    return Material(**record["values"]) if record else Material.brass260()


def run_request(jam, impact) -> dict:
    """Everything a run's numbers depend on: its parameters, its material and the hash of the code
    that makes them. A run records it (params.json "request"); it is done only when that equals this."""
    return json.loads(json.dumps({"jam": jam.as_dict(), "impact": impact.as_dict(),
                                  "material": material_record(jam.material),
                                  "code": sources_hash(RUN_SOURCES)}))


def run_is_done(directory, request: dict) -> bool:
    """A finished run (summary.json) whose recorded request equals `request`: not one made by hand
    with other options, by other code, or interrupted."""
    directory = Path(directory)
    try:
        recorded = json.loads((directory / "params.json").read_text()).get("request")
        return (directory / "summary.json").exists() and recorded == request
    except (OSError, json.JSONDecodeError):
        return False


def state_is_done(directory, params) -> bool:
    """A cached state whose manifest (written last) records these parameters, their material as its
    file is now, and the code that decides a state, and whose file matches its checksum: anything
    else is rebuilt, never used."""
    directory = Path(directory)
    manifest, state = directory / "manifest.json", directory / "state.yade.gz"
    if not (manifest.exists() and state.exists()):
        return False
    try:
        m = json.loads(manifest.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return (m.get("params") == json.loads(json.dumps(params.as_dict()))
            and m.get("code") == sources_hash(STATE_SOURCES)
            and m.get("material") == material_record(params.material)
            and m.get("sha256") == file_sha256(state))
