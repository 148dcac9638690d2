"""Keeps Numba's on-disk cache of the core's compiled kernels consistent with their sources.

Numba checks a cached kernel against its own source file only: a change in a kernel it calls
from another file goes unseen (Numba's documentation, "Notes on caching"). The integrator's
loop (rigid/integrator.py) compiles in the scheme (integration/dop853.py), the model
(rigid/dynamics.py), the reel laws (control/reel_law.py), the orbit and the frame terms, so an
edit of any of them would leave a stale loop. `refresh`, run when the core is imported, hashes
the sources of every module with kernels and, when the digest kept beside the core's cache
differs, deletes their cache files (each in the cache folder of its own sub-package).
"""

import hashlib
from pathlib import Path

CORE = Path(__file__).resolve().parents[1]
# the modules with kernels, as paths in core/ without '.py'
KERNEL_MODULES = ('status', 'environment/orbit', 'environment/rotating_frame',
                  'control/reel_law', 'rigid/dynamics', 'integration/dop853', 'rigid/integrator',
                  'probe/propagator', 'lumped/tether', 'lumped/integrator',
                  'integration/block_tridiagonal', 'lumped/implicit', 'lumped/radau')
STAMP = 'phobos-kernels.sha256'


def digest(sources) -> str:
    """SHA-256 over the given source files, in order."""
    h = hashlib.sha256()
    for path in sources:
        h.update(Path(path).read_bytes())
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


def refresh(folder: Path | None = None, modules=KERNEL_MODULES, source_dir: Path = CORE) -> bool:
    """Delete the cached kernels of `modules` if their sources changed since the last call.

    `folder` holds the stamp and every module's cache (default: the stamp in core's cache
    folder, each module's cache in its own folder's). Returns whether it deleted. Without a
    writable cache folder there is nothing to do.
    """
    stamp_folder = cache_folder() if folder is None else Path(folder)
    if stamp_folder is None:
        return False
    stamp = stamp_folder / STAMP
    now = digest(source_dir / f'{name}.py' for name in modules)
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
