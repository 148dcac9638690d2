"""The core's guard against stale Numba caches: a change in any source of the core drops them."""

import ast
import shutil
import subprocess
import sys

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
    args = {'folder': cache, 'source_dir': sources}
    assert kernel_cache.refresh(**args)                    # no stamp yet: start clean
    files = _fake_cache(cache, modules)
    assert not kernel_cache.refresh(**args)                # unchanged sources: cache kept
    assert sorted(p.name for p in cache.glob('c*')) == files
    (sources / 'callee.py').write_text('# callee, edited\n')
    assert kernel_cache.refresh(**args)                    # the callee alone changed
    assert not list(cache.glob('c*'))                      # the caller's cache went too
    assert (cache / 'other.kernel-3.py311.nbi').exists()   # other modules' caches stay


def test_a_change_in_a_module_without_kernels_drops_the_kernels_that_read_it(tmp_path):
    # the probe's kernels compile in probe/atmosphere.py's and read environment/constants.py:
    # an edit of either alone must drop the propagator's cached kernels
    sources, cache = tmp_path / 'core', tmp_path / 'cache'
    shutil.copytree(kernel_cache.CORE, sources, ignore=shutil.ignore_patterns('__pycache__'))
    cache.mkdir()
    assert kernel_cache.refresh(folder=cache, source_dir=sources)
    for edited in ('probe/atmosphere.py', 'environment/constants.py'):
        files = _fake_cache(cache, ('propagator',))
        assert not kernel_cache.refresh(folder=cache, source_dir=sources)
        assert sorted(p.name for p in cache.glob('propagator.*')) == files
        with open(sources / edited, 'a') as source:
            source.write('# edited\n')
        assert kernel_cache.refresh(folder=cache, source_dir=sources), edited
        assert not list(cache.glob('propagator.*')), edited


def test_the_stamp_beside_the_real_cache_matches_the_sources():
    folder = kernel_cache.cache_folder()
    assert folder is not None
    modules = kernel_cache.core_modules()
    assert {'probe/atmosphere', 'environment/constants', 'rigid/integrator'} <= set(modules)
    expected = kernel_cache.digest(kernel_cache.CORE, modules)
    assert (folder / kernel_cache.STAMP).read_text() == expected


def test_every_kernel_of_the_core_is_made_with_the_refreshing_njit():
    """No module of the core takes numba's njit or jit directly: the cache refresh comes first."""
    direct, users = [], []
    for path in sorted(kernel_cache.CORE.rglob('*.py')):
        if path.name == 'kernel_cache.py':
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and \
                    node.module.split('.')[0] == 'numba':
                direct += [f'{path.name}: {a.name}' for a in node.names
                           if a.name in ('njit', 'jit')]
            if isinstance(node, ast.Attribute) and node.attr in ('njit', 'jit') and \
                    isinstance(node.value, ast.Name) and node.value.id == 'numba':
                direct.append(f'{path.name}: numba.{node.attr}')
            if isinstance(node, ast.ImportFrom) and node.module and \
                    node.module.endswith('kernel_cache'):
                users.append(path.name)
    assert direct == []
    assert {'dynamics.py', 'propagator.py', 'tether.py', 'atmosphere.py'} <= set(users)


def test_the_recorder_and_the_bag_reader_start_without_numba():
    # a process that compiles nothing pays neither Numba's import nor the cache's refresh
    code = ('import sys\n'
            'import phobos_elevator_ros.nodes.recorder, phobos_elevator_ros.bag.reader\n'
            'import phobos_elevator_ros.core.errors\n'
            'print(sorted(m for m in ("numba", "scipy") if m in sys.modules))\n')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == '[]'
