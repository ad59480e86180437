"""Where awoisv_ros finds its files: config YAMLs, scenarios, tube tables and the CAN DBC.

A resource has a path relative to the package's share layout: ``config/mpc.yaml``,
``config/scenarios/case1.yaml``, ``data/tube_table.json``, ``dbc/awoisv.dbc``. It is looked up in
this order, the first existing file wins:

1. an explicit path (a node parameter or a command-line flag), used as given;
2. ``ament``: the share directory of a colcon install, ``<prefix>/share/awoisv_ros`` (only when
   ament_index_python is importable and AMENT_PREFIX_PATH lists the package);
3. ``package``: the data installed inside the Python packages (pip / wheel):
   ``awoisv_ros/config``, ``awoisv_ros/data``, ``msg_bridge/awoisv.dbc``;
4. ``source``: the source tree the package was imported from (editable install, checkout).

Nothing is searched or read at import time; every call looks afresh, so a changed
AMENT_PREFIX_PATH takes effect.
"""
from __future__ import annotations

from dataclasses import dataclass
from importlib import util
from pathlib import Path

PACKAGE = "awoisv_ros"
ORIGINS = ("ament", "package", "source")

# Share-layout prefix -> (Python package holding the installed copy, its sub-directory there;
#                         source-tree directory relative to the repository root).
_LAYOUT = {
    "config": ((PACKAGE, "config"), "config"),
    "data": ((PACKAGE, "data"), "awoisv_ros/data"),
    "dbc": (("msg_bridge", ""), "msg_bridge"),
}


@dataclass(frozen=True)
class Located:
    """A found resource: its path and where it came from (explicit | ament | package | source)."""

    path: Path
    origin: str

    def __str__(self) -> str:
        return f"{self.path} ({self.origin})"


def _package_dir(package: str) -> Path | None:
    spec = util.find_spec(package)
    if spec is None or not spec.submodule_search_locations:
        return None
    return Path(next(iter(spec.submodule_search_locations)))


def ament_share_dir() -> Path | None:
    """<prefix>/share/awoisv_ros of a colcon install on AMENT_PREFIX_PATH, else None."""
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(PACKAGE))
    except (ImportError, LookupError, OSError, ValueError):
        return None


def source_root() -> Path | None:
    """Repository root when awoisv_ros is imported from a source tree (has package.xml and config/)."""
    package = _package_dir(PACKAGE)
    if package is None:
        return None
    root = package.resolve().parent
    if (root / "package.xml").is_file() and (root / "config").is_dir():
        return root
    return None


def search_dirs(kind: str) -> list[tuple[str, Path]]:
    """(origin, directory) candidates for a share-layout prefix ('config', 'data', 'dbc'), in order."""
    if kind not in _LAYOUT:
        raise ValueError(f"unknown resource kind {kind!r}; one of {', '.join(_LAYOUT)}")
    (package, subdir), source_rel = _LAYOUT[kind]
    out = []
    share = ament_share_dir()
    if share is not None:
        out.append(("ament", share / kind))
    installed = _package_dir(package)
    root = source_root()
    if installed is not None:
        installed = installed / subdir if subdir else installed
        # In a source tree the package's own directory IS the source: report it as such.
        in_source = root is not None and installed.resolve() == (root / source_rel).resolve()
        if not in_source:
            out.append(("package", installed))
    if root is not None:
        out.append(("source", root / source_rel))
    return out


def locate(relative: str | Path, explicit: str | Path | None = None) -> Located:
    """The file `relative` (share layout, e.g. 'config/mpc.yaml'), or `explicit` when given.

    An explicit relative path that does not exist from the working directory is looked up as a
    resource name under the same directory (e.g. vehicle_file: my_vehicle.yaml -> config/).
    Raises FileNotFoundError listing every place searched.
    """
    relative = Path(relative)
    kind = relative.parts[0]
    rest = Path(*relative.parts[1:])
    if explicit not in (None, ""):
        path = Path(explicit).expanduser()
        if path.is_absolute() or path.exists():
            if not path.exists():
                raise FileNotFoundError(f"{path} does not exist")
            return Located(path, "explicit")
        rest = Path(*relative.parts[1:-1]) / path
    tried = []
    for origin, directory in search_dirs(kind):
        candidate = directory / rest
        if candidate.is_file():
            return Located(candidate, origin)
        tried.append(str(candidate))
    wanted = explicit if explicit not in (None, "") else relative
    raise FileNotFoundError(f"cannot find {wanted}; searched: {', '.join(tried) or 'nowhere (no install found)'}")


def config_file(name: str, explicit: str | Path | None = None) -> Path:
    """A config file by name ('mpc.yaml', 'scenarios/case1.yaml') or an explicit path."""
    return locate(Path("config") / name, explicit).path


def scenario_dirs() -> list[Path]:
    """Existing scenario directories, in search order."""
    dirs = []
    for _, directory in search_dirs("config"):
        d = directory / "scenarios"
        if d.is_dir() and d.resolve() not in [u.resolve() for u in dirs]:
            dirs.append(d)
    return dirs


def tube_table_file() -> Path | None:
    """The shipped tube table (data/tube_table.json), or None when none is installed."""
    try:
        return locate("data/tube_table.json").path
    except FileNotFoundError:
        return None


def dbc_file(explicit: str | Path | None = None) -> Path:
    """The CAN database (dbc/awoisv.dbc) or an explicit DBC file."""
    return locate("dbc/awoisv.dbc", explicit).path


def shipped_paths() -> set[Path]:
    """Every installed or source copy of the shipped data directory (never overwritten by tools)."""
    return {directory.resolve() for _, directory in search_dirs("data")}


def describe(relative: str | Path) -> str:
    """'<path> (<origin>)' of a resource for --help texts, or why it was not found."""
    try:
        return str(locate(relative))
    except FileNotFoundError as exc:
        return f"<not found: {exc}>"
