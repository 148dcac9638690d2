"""Numba's `njit` for the core, with its on-disk cache kept consistent with the core's sources.

Numba checks a cached kernel against its own source file only: a change in anything it
compiles in from another file goes unseen (Numba's documentation, "Notes on caching"). The
integrator's loop (rigid/integrator.py) compiles in the scheme (integration/dop853.py), the
model (rigid/dynamics.py), the reel laws (control/reel_law.py), the orbit, the frame terms and
the constants they read, so an edit of any of them would leave a stale loop. Every kernel of
the core is made with the `njit` of this module: importing it runs `refresh` first, which
hashes every source file of the core and, when the digest kept beside the core's cache
differs, deletes the cache files of every module (each in the cache folder of its own
sub-package). A process that compiles nothing (the recorder, the bag tools) imports neither
this module nor Numba.
"""

import hashlib
from pathlib import Path

from numba import njit

CORE = Path(__file__).resolve().parents[1]
STAMP = 'phobos-kernels.sha256'
__all__ = ['njit', 'refresh']


def core_modules(source_dir: Path = CORE) -> tuple:
    """Every module of the core, as paths in `source_dir` without '.py', sorted."""
    return tuple(sorted(str(p.relative_to(source_dir).with_suffix('')).replace('\\', '/')
                        for p in source_dir.rglob('*.py')))


def digest(source_dir: Path, modules) -> str:
    """SHA-256 over the given modules' names and sources, in order."""
    h = hashlib.sha256()
    for name in modules:
        h.update(name.encode() + b'\0' + (source_dir / f'{name}.py').read_bytes())
    return h.hexdigest()


def cache_folder(source: Path = CORE / '__init__.py') -> Path | None:
    """Where Numba caches the kernels of the folder of `source` (by default core/ itself).

    The first locator Numba itself would use (NUMBA_CACHE_DIR, the in-tree __pycache__, the
    user-wide cache).
    """
    try:        # numba's own (private) list of locators, in the order it tries them
        from numba.core.caching import CacheImpl
        locators = CacheImpl._locator_classes
    except (ImportError, AttributeError):
        return None
    for locator_class in locators:
        locator = locator_class.from_function(cache_folder, str(source))
        if locator is not None:
            return Path(locator.get_cache_path())
    return None


def refresh(folder: Path | None = None, source_dir: Path = CORE) -> bool:
    """Delete the cached kernels of the core's modules if any source changed since the last call.

    `folder` holds the stamp and every module's cache (default: the stamp in core's cache
    folder, each module's cache in its own folder's). Returns whether it deleted. Without a
    writable cache folder there is nothing to do.
    """
    stamp_folder = cache_folder() if folder is None else Path(folder)
    if stamp_folder is None:
        return False
    stamp = stamp_folder / STAMP
    modules = core_modules(source_dir)
    now = digest(source_dir, modules)
    try:
        if stamp.read_text() == now:
            return False
    except OSError:
        pass
    for name in modules:
        here = cache_folder(source_dir / f'{name}.py') if folder is None else Path(folder)
        if here is None:
            continue
        stem = Path(name).name
        for cached in (*here.glob(f'{stem}.*.nbi'), *here.glob(f'{stem}.*.nbc')):
            cached.unlink(missing_ok=True)
    try:
        stamp.write_text(now)
    except OSError:
        pass
    return True


refresh()
