"""Tests for msg_bridge.bus.open_bus.

Only the in-process `virtual` interface carries traffic here; the socketcan round trip
needs an existing vcan0 and is skipped otherwise.
"""

import itertools
import math
from pathlib import Path

import pytest

from msg_bridge.bus import VCAN_SETUP, ChannelNotFoundError, open_bus
from msg_bridge.codec import AwoisvCodec, DriveCommand, decode_frame

_channel_ids = itertools.count()
HAVE_VCAN0 = Path("/sys/class/net/vcan0").exists()


@pytest.fixture
def channel():
    """Return a virtual channel name no other test uses."""
    return f"awoisv-test-bus-{next(_channel_ids)}"


def _round_trip(tx, rx):
    frames = AwoisvCodec(2).encode_cycle([0.1, -0.2, math.pi / 2, 0.0], 3.0, 1.5)
    for f in frames:
        tx.send(f, timeout=0.1)
    received = [rx.recv(timeout=1.0) for _ in frames]
    assert all(r is not None for r in received), "frame lost"
    assert [r.arbitration_id for r in received] == [f.arbitration_id for f in frames]
    assert [bytes(r.data) for r in received] == [bytes(f.data) for f in frames]
    assert all(not r.is_extended_id and r.dlc == 8 for r in received)
    drive = decode_frame(received[-1])
    assert isinstance(drive, DriveCommand) and drive.speed_mps == pytest.approx(3.0)
    assert decode_frame(received[1]).left_rad == pytest.approx(math.pi / 2)


def test_virtual_round_trip_between_two_buses(channel):
    with open_bus("virtual", channel) as tx, open_bus("virtual", channel) as rx:
        _round_trip(tx, rx)
        assert tx.recv(timeout=0.0) is None  # a virtual bus does not hear itself by default


def test_virtual_channels_are_isolated(channel):
    with open_bus("virtual", channel) as tx, open_bus("virtual", channel + "-other") as rx:
        tx.send(AwoisvCodec().encode_drive(0.0, 1.0))
        assert rx.recv(timeout=0.05) is None


@pytest.mark.parametrize("interface", ["pcan", "kvaser", "", None, "VIRTUAL"])
def test_unsupported_interface(interface):
    with pytest.raises(
        ValueError,
        match=r"interface: .* not supported; use one of virtual, socketcan, udp_multicast",
    ):
        open_bus(interface, "x")


@pytest.mark.parametrize("bitrate", [0, -500000, 500000.0, "500k", True])
def test_bad_bitrate(bitrate, channel):
    with pytest.raises(ValueError, match="bitrate"):
        open_bus("virtual", channel, bitrate=bitrate)


def test_missing_channel_name():
    with pytest.raises(ValueError, match="channel: virtual needs a channel name"):
        open_bus("virtual", None)
    with pytest.raises(ValueError, match="channel: socketcan needs a channel name"):
        open_bus("socketcan", "")


def test_can_fd_refused(channel):
    with pytest.raises(ValueError, match=r"fd: .*classic CAN"):
        open_bus("virtual", channel, fd=True)


def test_socketcan_missing_channel_explains_vcan_setup():
    name = "awoisvnone0"
    assert not Path("/sys/class/net", name).exists()
    with pytest.raises(ChannelNotFoundError) as err:
        open_bus("socketcan", name)
    text = str(err.value)
    assert f"'{name}' does not exist" in text
    assert "sudo ip link add dev vcan0 type vcan && sudo ip link set up vcan0" in text
    assert VCAN_SETUP in text and "modprobe vcan" in text


def test_socketcan_rejects_non_can_interface_and_bad_names():
    with pytest.raises(ChannelNotFoundError, match="'lo' is not a CAN interface"):
        open_bus("socketcan", "lo")
    with pytest.raises(ValueError, match="not a network interface name"):
        open_bus("socketcan", "../lo")


@pytest.mark.skipif(
    not HAVE_VCAN0, reason="no vcan0 on this machine (this kernel may lack the vcan module); create it "
                           "with: sudo modprobe vcan && " + VCAN_SETUP + " (docs/can.md)"
)
def test_socketcan_vcan0_round_trip():
    with open_bus("socketcan", "vcan0") as tx, open_bus("socketcan", "vcan0") as rx:
        _round_trip(tx, rx)
