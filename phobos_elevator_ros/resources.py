"""Where the package's installed files are: the built-in scenarios under config/."""

from pathlib import Path
import sys

PACKAGE = 'phobos_elevator_ros'


def config_dir() -> Path:
    """config/ of the source checkout (editable installs), else the installed share/ folder."""
    source = Path(__file__).resolve().parent.parent
    if (source / 'package.xml').is_file() and (source / 'config').is_dir():
        return source / 'config'
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE)) / 'config'
    except (ImportError, LookupError, OSError, ValueError):
        return Path(sys.prefix) / 'share' / PACKAGE / 'config'
