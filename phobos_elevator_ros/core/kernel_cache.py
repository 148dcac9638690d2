"""Keeps Numba's on-disk cache of the core's compiled kernels consistent with their sources.

Numba checks a cached kernel against its own source file only: a change in a kernel it calls
from another file goes unseen (Numba's documentation, "Notes on caching"). The integrator's
loop (integrator.py) compiles in the scheme (dop853.py), the model (elevator_dynamics.py), the
reel laws (reel_law.py), the orbit and the frame terms, so an edit of any of them would leave
a stale loop. `refresh`, run when the core is imported, hashes the sources of every module
with kernels and, when the digest kept beside the cache differs, deletes their cache files.
"""

import hashlib
from pathlib import Path

HERE = Path(__file__).resolve().parent
KERNEL_MODULES = ('status', 'orbit', 'rotating_frame', 'reel_law', 'elevator_dynamics',
                  'dop853', 'integrator', 'probe_propagator', 'lumped_tether',
                  'lumped_integrator', 'block_tridiagonal', 'lumped_implicit',
                  'lumped_radau')
STAMP = 'phobos-kernels.sha256'


def digest(sources) -> str:
    """SHA-256 over the given source files, in order."""
    h = hashlib.sha256()
    for path in sources:
        h.update(Path(path).read_bytes())
    return h.hexdigest()


def cache_folder() -> Path | None:
    """Where Numba caches this folder's kernels.

    The first locator Numba itself would use (NUMBA_CACHE_DIR, the in-tree __pycache__, the
    user-wide cache).
    """
    try:        # numba's own (private) list of locators, in the order it tries them
        from numba.core.caching import CacheImpl
        locators = CacheImpl._locator_classes
    except (ImportError, AttributeError):
        return None
    for locator_class in locators:
        locator = locator_class.from_function(cache_folder, __file__)
        if locator is not None:
            return Path(locator.get_cache_path())
    return None


def refresh(folder: Path | None = None, modules=KERNEL_MODULES, source_dir: Path = HERE) -> bool:
    """Delete the cached kernels of `modules` if their sources changed since the last call.

    Returns whether it did. Without a writable cache folder there is nothing to do.
    """
    folder = cache_folder() if folder is None else Path(folder)
    if folder is None:
        return False
    stamp = folder / STAMP
    now = digest(source_dir / f'{name}.py' for name in modules)
    try:
        if stamp.read_text() == now:
            return False
    except OSError:
        pass
    for name in modules:
        for cached in (*folder.glob(f'{name}.*.nbi'), *folder.glob(f'{name}.*.nbc')):
            cached.unlink(missing_ok=True)
    try:
        stamp.write_text(now)
    except OSError:
        pass
    return True
