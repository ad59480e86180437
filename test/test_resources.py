"""awoisv_ros.resources: explicit path -> ament share directory -> package data -> source tree."""
import subprocess
import sys
from pathlib import Path

import pytest

from awoisv_ros import resources

REPO = Path(__file__).resolve().parents[1]


def _ament_prefix(tmp_path, monkeypatch, files=("config/mpc.yaml",)) -> Path:
    prefix = tmp_path / "prefix"
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True)
    (index / "awoisv_ros").write_text("")
    share = prefix / "share" / "awoisv_ros"
    for rel in files:
        (share / rel).parent.mkdir(parents=True, exist_ok=True)
        (share / rel).write_text("# test copy\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    return share


def test_source_tree_is_the_fallback_of_a_checkout(monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    found = resources.locate("config/mpc.yaml")
    assert found == resources.Located(REPO / "config" / "mpc.yaml", "source")
    assert resources.locate("data/tube_table.json").path == REPO / "awoisv_ros" / "data" / "tube_table.json"
    assert resources.dbc_file() == REPO / "msg_bridge" / "awoisv.dbc"
    assert resources.source_root() == REPO


def test_ament_share_directory_comes_before_the_source_tree(tmp_path, monkeypatch):
    share = _ament_prefix(tmp_path, monkeypatch)
    assert resources.locate("config/mpc.yaml") == resources.Located(share / "config" / "mpc.yaml", "ament")
    # a file the share directory lacks falls through to the next place
    assert resources.locate("config/plant.yaml").origin == "source"


def test_an_ament_prefix_without_the_index_entry_is_not_used(tmp_path, monkeypatch):
    share = tmp_path / "prefix" / "share" / "awoisv_ros" / "config"
    share.mkdir(parents=True)
    (share / "mpc.yaml").write_text("# not indexed\n")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path / "prefix"))
    assert resources.locate("config/mpc.yaml").origin == "source"


def test_explicit_path_wins_and_relative_names_are_searched(tmp_path, monkeypatch):
    share = _ament_prefix(tmp_path, monkeypatch, files=("config/mpc.yaml", "config/my_vehicle.yaml"))
    mine = tmp_path / "mine.yaml"
    mine.write_text("vehicle: {}\n")
    assert resources.locate("config/vehicle_4axle.yaml", mine) == resources.Located(mine, "explicit")
    assert resources.config_file("vehicle_4axle.yaml", "my_vehicle.yaml") == share / "config" / "my_vehicle.yaml"
    with pytest.raises(FileNotFoundError, match="no_such.yaml; searched: .*prefix"):
        resources.config_file("vehicle_4axle.yaml", "no_such.yaml")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        resources.config_file("vehicle_4axle.yaml", tmp_path / "absent.yaml")


def test_missing_file_parameter_is_a_value_error_naming_the_places():
    pytest.importorskip("rclpy")
    from awoisv_ros.nodes.params import config_path
    with pytest.raises(ValueError, match="cannot find no_such_vehicle.yaml; searched"):
        config_path("no_such_vehicle.yaml", "vehicle_4axle.yaml")


def test_importing_the_package_reads_no_config_file():
    """Import every module (nodes included): none of the package's YAML or JSON files is opened."""
    code = """
import sys, pkgutil, importlib
opened = []
sys.addaudithook(lambda ev, args: opened.append(str(args[0])) if ev == "open" and isinstance(args[0], str) else None)
import awoisv_ros
for m in pkgutil.walk_packages(awoisv_ros.__path__, "awoisv_ros."):
    importlib.import_module(m.name)
print("\\n".join(p for p in opened
                if p.endswith((".yaml", ".json")) and p.startswith(sys.argv[1]) and "/.venv/" not in p))
"""
    proc = subprocess.run([sys.executable, "-c", code, str(REPO)], capture_output=True, text=True, timeout=300,
                          cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.split() == []


def test_tube_synthesis_never_overwrites_the_shipped_table_unless_asked(capsys):
    from awoisv_ros.closed_loop import tube_synthesis
    shipped = resources.tube_table_file()
    before = shipped.read_bytes()
    with pytest.raises(SystemExit) as exc:
        tube_synthesis.main([])   # --out is required
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        tube_synthesis.main(["--out", str(shipped)])
    assert exc.value.code == 2 and "--overwrite-shipped" in capsys.readouterr().err
    assert shipped.read_bytes() == before
