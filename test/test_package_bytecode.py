"""`make install` leaves current bytecode for every module of the package (Makefile, SOURCES).

Where PYTHONDONTWRITEBYTECODE is set Python never writes it, and every process compiles each
module it imports from source again; a module whose bytecode is missing or stale here costs
that in every node, tool and test process.
"""

import importlib.util
import os
from pathlib import Path
import struct
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
STAMP = Path(sys.prefix) / '.stamp-bytecode'


def stale(source: Path) -> bool:
    """Tell whether the bytecode of `source` is missing or was compiled from another version."""
    cached = Path(importlib.util.cache_from_source(source))
    if not cached.is_file():
        return True
    header = cached.read_bytes()[:16]
    if header[:4] != importlib.util.MAGIC_NUMBER:
        return True
    (flags,) = struct.unpack('<I', header[4:8])
    if flags & 1:            # hash-based (PEP 552; compileall's default under SOURCE_DATE_EPOCH)
        return header[8:16] != importlib.util.source_hash(source.read_bytes())
    mtime, size = struct.unpack('<II', header[8:16])
    stat = os.stat(source)
    return mtime != int(stat.st_mtime) & 0xFFFFFFFF or size != stat.st_size & 0xFFFFFFFF


@pytest.mark.skipif(not STAMP.exists(), reason='not a venv made by make install')
def test_every_module_of_the_package_has_current_bytecode():
    sources = sorted((ROOT / 'phobos_elevator_ros').rglob('*.py'))
    assert len(sources) > 50
    assert [str(path.relative_to(ROOT)) for path in sources if stale(path)] == []
