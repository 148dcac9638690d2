"""The core's guard against stale Numba caches: a changed callee source drops the cache."""

from phobos_elevator_ros.core.integration import kernel_cache


def _fake_cache(folder, modules):
    names = []
    for name in modules:
        for suffix in ('nbi', '1.nbc'):
            path = folder / f'{name}.kernel-12.py311.{suffix}'
            path.write_bytes(b'compiled')
            names.append(path.name)
    return sorted(names)


def test_cache_files_go_when_any_kernel_source_changes(tmp_path):
    sources, cache = tmp_path / 'src', tmp_path / 'cache'
    sources.mkdir()
    cache.mkdir()
    modules = ('callee', 'caller')
    for name in modules:
        (sources / f'{name}.py').write_text(f'# {name}\n')
    (cache / 'other.kernel-3.py311.nbi').write_bytes(b'not ours')
    args = {'folder': cache, 'modules': modules, 'source_dir': sources}
    assert kernel_cache.refresh(**args)                    # no stamp yet: start clean
    files = _fake_cache(cache, modules)
    assert not kernel_cache.refresh(**args)                # unchanged sources: cache kept
    assert sorted(p.name for p in cache.glob('c*')) == files
    (sources / 'callee.py').write_text('# callee, edited\n')
    assert kernel_cache.refresh(**args)                    # the callee alone changed
    assert not list(cache.glob('c*'))                      # the caller's cache went too
    assert (cache / 'other.kernel-3.py311.nbi').exists()   # other modules' caches stay


def test_the_stamp_beside_the_real_cache_matches_the_sources():
    folder = kernel_cache.cache_folder()
    assert folder is not None
    expected = kernel_cache.digest(kernel_cache.CORE / f'{name}.py'
                                   for name in kernel_cache.KERNEL_MODULES)
    assert (folder / kernel_cache.STAMP).read_text() == expected
