"""CPU wake-up latency request of real-time HIL runs (awoisv_ros.hil.pm_qos)."""
import struct

from awoisv_ros.hil import pm_qos


def test_request_writes_zero_and_releases_the_file(tmp_path):
    device = tmp_path / "cpu_dma_latency"      # a stand-in for the device: what gets written
    device.write_bytes(b"")
    with pm_qos.low_latency(True, str(device)) as status:
        assert status == "held"
        assert struct.unpack("i", device.read_bytes()) == (0,)


def test_unavailable_device_is_reported_not_raised(tmp_path):
    with pm_qos.low_latency(True, str(tmp_path / "missing")) as status:
        assert status.startswith("unavailable")


def test_disabled_request_touches_nothing(tmp_path):
    with pm_qos.low_latency(False, str(tmp_path / "missing")) as status:
        assert status == "off"
    assert not (tmp_path / "missing").exists()
