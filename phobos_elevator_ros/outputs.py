"""Output folders of the commands.

Checked before anything runs, written through a working folder of the run's own, moved into place
when complete; and what every output records of its making.

`check_output_path` is the one check of an output path (`launch --bag`, `simulate`/`sweep`/`plot
--out`). `OutputFolder` is the writing of `simulate` and `sweep`:

- the default folder `runs/<name>-<UTC time to the microsecond>Z-<6 random hex digits>` cannot
  collide with another run's;
- the working folder `<out>.partial` is created with `os.mkdir`, which fails if it exists: a run
  never writes into, or removes, a folder it did not create (an existing one is refused);
- when the files are complete, the working folder is renamed to `out`; into an existing folder
  (empty, or not empty with `--force`) each file replaces its namesake, the tool's own outputs
  (`names`) left there by an earlier run are removed, and nothing else is touched;
- on any failure the run removes what it created (the working folder, the parent folders it
  made); a failed write (a full disk, EFBIG, EIO) is `OutputError`: one line, exit status 1.

`estimate` bounds what a run will write and hold before it starts (`check_size` refuses a run
above SIZE_LIMIT_BYTES, for `simulate`, each run of a `sweep` and `launch`).
"""

from dataclasses import dataclass
from datetime import datetime, timezone
import errno
import math
import os
from pathlib import Path
import re
import secrets
import shutil
import subprocess

from . import __version__
from .core.errors import ConfigurationError, OutputError

MIN_FREE_BYTES = 1024 * 1024       # what `simulate`/`sweep` need free to start writing

# the probe's flight: time since release, rotating barycentric frame, Mars-centred inertial axes
PROBE_COLUMNS = ('t_s', 'x_rot_m', 'y_rot_m', 'vx_rot_mps', 'vy_rot_mps',
                 'x_mars_inertial_m', 'y_mars_inertial_m', 'vx_mars_inertial_mps',
                 'vy_mars_inertial_mps', 'altitude_m', 'airspeed_mps', 'dynamic_pressure_Pa',
                 'heat_flux_W_per_m2')
SIZE_LIMIT_BYTES = 2 * 1024 ** 3   # a run's files plus its memory
CELL_BYTES = 19                    # '%.12g' is at most 18 characters, then , or newline
# memory, measured and rounded up: per sample (series, dense output, CSV table: about 700), per
# node and sample (the logged state 48, the node table 56, its figures), per node of the chain
# (the integrator's stages and work arrays: about 1600), per second of probe flight (its steps)
MEMORY_BYTES_PER_SAMPLE = 800
MEMORY_BYTES_PER_NODE_SAMPLE = 200
MEMORY_BYTES_PER_NODE = 2048
MEMORY_BYTES_PER_FLIGHT_S = 8
PROBE_ROWS = 2000                  # probe_propagator.ProbeOptions.samples


@dataclass(frozen=True)
class SizeEstimate:
    """Upper bounds of a run: samples, the chain's nodes (0: rigid), files (name -> bytes).

    `memory` in bytes; `parameters` names the settings behind the largest share.
    """

    samples: int
    nodes: int
    files: dict
    memory: int
    parameters: tuple

    @property
    def file_bytes(self) -> int:
        return sum(self.files.values())

    @property
    def total(self) -> int:
        return self.file_bytes + self.memory


def estimate(sc) -> SizeEstimate:
    """Bound the outputs and the memory of a run of scenario `sc` before it starts."""
    from .core import scenario
    from .core.lumped.simulation import node_bound, NODE_COLUMNS
    from .core.rigid.simulation import COLUMNS
    # the telemetry instants, t = 0, the law's phase boundaries (at most 4) and the end
    samples = int(scenario.planned_duration_s(sc) * sc.telemetry_rate_hz) + 6
    nodes = node_bound(sc) if sc.tether_model == 'lumped' else 0
    files = {'timeseries.csv': samples * len(COLUMNS) * CELL_BYTES}
    if nodes:
        files['tether_nodes.csv'] = samples * nodes * len(NODE_COLUMNS) * CELL_BYTES
    flight_s = sc.probe_max_time_s if sc.release_length_m > 0.0 else 0.0
    if flight_s:
        files['probe_trajectory.csv'] = PROBE_ROWS * len(PROBE_COLUMNS) * CELL_BYTES
    rate, element = ('telemetry_rate_hz',), ('telemetry_rate_hz', 'tether_max_element_m')
    held = {rate: samples * MEMORY_BYTES_PER_SAMPLE,
            element: samples * nodes * MEMORY_BYTES_PER_NODE_SAMPLE,
            ('tether_max_element_m',): nodes * MEMORY_BYTES_PER_NODE,
            ('probe_max_time_s',): math.ceil(flight_s * MEMORY_BYTES_PER_FLIGHT_S)}
    shares = {**held, rate: held[rate] + files['timeseries.csv'],
              element: held[element] + files.get('tether_nodes.csv', 0)}
    memory = sum(held.values())
    return SizeEstimate(samples, nodes, files, memory, max(shares, key=shares.get))


def check_size(sc, limit: int = SIZE_LIMIT_BYTES, files: bool = True, per: str = '') -> None:
    """Refuse (ConfigurationError) a run whose estimated files and memory exceed `limit`.

    `files` False counts the memory only (a sweep's run writes no files); `per` says how the
    limit was shared (e.g. ' per run (2 GiB over 4 workers)').
    """
    est = estimate(sc)
    size = est.total if files else est.memory
    if size <= limit:
        return
    names = est.parameters
    value = getattr(sc, names[0]) if len(names) == 1 else tuple(getattr(sc, n) for n in names)
    what = f'{est.samples:.3g} samples'
    if est.nodes:
        what += f' of up to {est.nodes} nodes'
    listed = ', '.join(f'{name} {size / 1e9:.2g} GB' for name, size in est.files.items())
    held = (f'about {est.file_bytes / 1e9:.2g} GB of files ({listed}) and {est.memory / 1e9:.2g}'
            ' GB of memory' if files else f'about {est.memory / 1e9:.2g} GB of memory')
    hints = {'telemetry_rate_hz': 'lower telemetry_rate_hz or shorten the run',
             'tether_max_element_m': 'raise tether_max_element_m',
             'probe_max_time_s': 'lower probe_max_time_s'}
    raise ConfigurationError(
        ', '.join(names), value,
        f'{what} take {held}, above the limit of {limit / 1024 ** 3:.3g} GiB{per}; '
        + ', '.join(hints[name] for name in names) + ', or pass --allow-large')


def default_folder(name: str) -> Path:
    """runs/<name>-<UTC time to the microsecond>Z-<6 random hex digits> (name made path-safe)."""
    safe = re.sub(r'[^A-Za-z0-9._-]+', '_', name).lstrip('.')[:64] or 'run'
    stamp = datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%S.%fZ')
    return Path('runs') / f'{safe}-{stamp}-{secrets.token_hex(3)}'


def check_output_path(path: Path, option: str, min_free_bytes: int, needs: str,
                      non_empty: str | None = 'exists and is not empty') -> None:
    """Raise ConfigurationError(option, path, ...) if outputs cannot be created at `path`.

    `path` must not exist, or be a folder (empty unless `non_empty` is None; `non_empty` is the
    reason given otherwise); its nearest existing ancestor must be a folder on a writable file
    system (os.access: for root still refuses a read-only one) with `min_free_bytes` free
    (`needs`, e.g. 'a bag needs', says for what).
    """
    def refuse(reason):
        raise ConfigurationError(option, str(path), reason)

    absolute = Path(os.path.abspath(path))
    if absolute.exists() or absolute.is_symlink():
        if not absolute.is_dir():
            refuse('exists and is not a folder')
        if non_empty is not None and any(absolute.iterdir()):
            refuse(non_empty)
        target = absolute
    else:
        target = absolute.parent
        while not target.exists() and target != target.parent:
            target = target.parent
        if not target.is_dir():
            refuse(f'{target} is a file, not a folder')
    try:
        st = os.statvfs(target)
    except OSError as error:
        refuse(f'{target}: {error.strerror}')
    if st.f_flag & os.ST_RDONLY:
        refuse(f'{target} is on a read-only file system')
    if not os.access(target, os.W_OK | os.X_OK):
        refuse(f'no permission to create files in {target}')
    free = st.f_bavail * st.f_frsize
    if free < min_free_bytes:
        refuse(f'only {free // 1024} KiB free on the file system of {target} '
               f'({needs} at least {min_free_bytes // 1024} KiB)')


class OutputFolder:
    """`with OutputFolder(out, names, force) as folder:` write into `folder.work` (see above)."""

    def __init__(self, out: Path, names, force: bool = False, option: str = '--out'):
        self.out = Path(out)
        self.names = tuple(names)
        self.option = option
        absolute = Path(os.path.realpath(self.out))     # the working folder sits beside it
        if absolute == Path.cwd() or not absolute.name:
            raise ConfigurationError(option, str(out), 'is the current or the root folder: name '
                                     'a folder for the outputs (e.g. runs/mine)')
        check_output_path(self.out, option, MIN_FREE_BYTES, 'the outputs need',
                          None if force else 'exists and is not empty (use --force to replace '
                                             'its outputs)')
        self.work = absolute.with_name(absolute.name + '.partial')
        self._into_existing = absolute.is_dir()
        self._created = []          # parent folders this run made, outermost first

    def __enter__(self) -> 'OutputFolder':
        missing = []
        parent = self.work.parent
        while not parent.exists():
            missing.append(parent)
            parent = parent.parent
        try:
            for folder in reversed(missing):
                try:
                    folder.mkdir()
                    self._created.append(folder)
                except FileExistsError:     # made meanwhile by another run: not ours
                    pass
            os.mkdir(self.work)
        except FileExistsError:
            self._remove_parents()
            raise ConfigurationError(self.option, str(self.out),
                                     f'its working folder {self.work} exists (another run writing '
                                     'there, or one left behind: remove it if it is not needed)'
                                     ) from None
        except OSError as error:
            self._remove_parents()
            raise ConfigurationError(self.option, str(self.out),
                                     f'cannot be created: {error.strerror}') from None
        return self

    def __exit__(self, kind, error, traceback) -> None:
        if kind is None:
            try:
                self._move_into_place()
                return
            except OSError as failure:      # (an OutputError, `out` taken meanwhile, keeps it)
                error = failure
        shutil.rmtree(self.work, ignore_errors=True)
        self._remove_parents()
        if isinstance(error, OSError):
            reason = error.strerror or str(error)
            raise OutputError(self.option, str(self.out),
                              f'writing the outputs failed ({reason}); nothing was kept') from None

    def _move_into_place(self) -> None:
        if not self._into_existing:
            try:
                os.rename(self.work, self.out)
            except OSError as error:
                if error.errno not in (errno.EEXIST, errno.ENOTEMPTY):
                    raise
                raise OutputError(self.option, str(self.out), 'was created by another program '
                                  f"during the run; this run's outputs are in {self.work}"
                                  ) from None
            return
        written = {entry.name for entry in os.scandir(self.work)}
        for name in set(self.names) - written:
            stale = self.out / name
            if stale.is_file() or stale.is_symlink():
                stale.unlink()
        for name in written:
            os.replace(self.work / name, self.out / name)
        os.rmdir(self.work)

    def _remove_parents(self) -> None:
        for folder in reversed(self._created):
            try:
                folder.rmdir()
            except OSError:
                break
        self._created = []


def git_revision() -> str | None:
    """`git rev-parse HEAD` of the source checkout this package runs from.

    Else None (an installed package, no git, not a checkout).
    """
    source = Path(__file__).resolve().parent.parent
    try:
        done = subprocess.run(['git', '-C', str(source), 'rev-parse', '--show-toplevel', 'HEAD'],
                              capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    lines = done.stdout.split('\n')
    if done.returncode or len(lines) < 2 or Path(lines[0]).resolve() != source:
        return None
    return lines[1].strip() or None


def provenance(parameters: dict, overrides: dict) -> dict:
    """Return what made an output: resolved parameters, --set overrides, version and revision."""
    return {'parameters': dict(parameters), 'overrides': dict(overrides),
            'package_version': __version__, 'git_revision': git_revision()}


# a bag's folder (launch, the launch file): writer.CHUNK_SIZE + 256 KiB, as the recorder
BAG_MIN_FREE_BYTES = 768 * 1024 + 256 * 1024


def check_bag_path(bag: Path) -> None:
    """Raise ConfigurationError('--bag', ...) if a bag cannot be created at `bag`."""
    check_output_path(bag, '--bag', BAG_MIN_FREE_BYTES, 'a bag needs')


def make_bag_dir(bag: Path) -> list[Path]:
    """Create `bag` and its missing parents; return the folders created, outermost first."""
    missing = []
    path = Path(os.path.abspath(bag))
    while not path.exists():
        missing.append(path)
        path = path.parent
    created = []
    try:
        for folder in reversed(missing):
            folder.mkdir()
            created.append(folder)
    except OSError as error:
        remove_folders(created)
        raise ConfigurationError('--bag', str(bag), f'cannot be created: {error.strerror}')
    return created


def remove_folders(created) -> None:
    """Remove the folders `make_bag_dir` created (innermost first), whatever they hold."""
    for folder in reversed(created):
        shutil.rmtree(folder, ignore_errors=True)
