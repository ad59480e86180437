"""Open a python-can bus for the AWOISV link: ``virtual``, ``socketcan`` or ``udp_multicast``.

All three carry classic CAN frames (11-bit IDs, DLC 8). udp_multicast delivers a bus's
own frames back to it, so a receiver must ignore the IDs it sends itself
(codec.TRACKER_TX_IDS / codec.ECU_TX_IDS; SteeringEcu already does).
"""

from __future__ import annotations

import importlib.util
import ipaddress
import numbers
from pathlib import Path

import can

SUPPORTED_INTERFACES = ("virtual", "socketcan", "udp_multicast")
DEFAULT_BITRATE = 500_000
DEFAULT_UDP_GROUP = "239.74.163.2"
VCAN_SETUP = "sudo ip link add dev vcan0 type vcan && sudo ip link set up vcan0"

_SYS_NET = Path("/sys/class/net")
_ARPHRD_CAN = "280"  # /sys/class/net/<dev>/type of CAN and vcan devices
_IFF_UP = 0x1
_IFNAMSIZ = 15  # longest Linux interface name


class ChannelNotFoundError(OSError):
    """The requested socketcan channel does not exist, is not CAN, or is down."""


def _check_socketcan_channel(channel: str, bitrate: int) -> None:
    if not channel or len(channel) > _IFNAMSIZ or "/" in channel or channel in (".", ".."):
        raise ValueError(f"channel: {channel!r} is not a network interface name")
    dev = _SYS_NET / channel
    if not dev.exists():
        raise ChannelNotFoundError(
            f"socketcan channel '{channel}' does not exist. For a virtual CAN bus create it "
            f"with: {VCAN_SETUP} (needs the vcan kernel module: sudo modprobe vcan). For a "
            f"real adapter: sudo ip link set {channel} up type can bitrate {bitrate}"
        )
    if (dev / "type").read_text().strip() != _ARPHRD_CAN:
        raise ChannelNotFoundError(
            f"'{channel}' is not a CAN interface (see `ip -details link show {channel}`)"
        )
    if not int((dev / "flags").read_text(), 16) & _IFF_UP:
        raise ChannelNotFoundError(
            f"socketcan channel '{channel}' is down: sudo ip link set up {channel}"
        )


def _check_udp_group(channel: str) -> None:
    try:
        group = ipaddress.ip_address(channel)
    except ValueError:
        raise ValueError(
            f"channel: {channel!r} is not an IP address; udp_multicast needs an IPv4 group"
        ) from None
    if group.version != 4 or not group.is_multicast:
        raise ValueError(
            f"channel: {channel} is not an IPv4 multicast group (224.0.0.0/4), "
            f"e.g. {DEFAULT_UDP_GROUP}"
        )


def open_bus(
    interface: str, channel: str | None = None, bitrate: int = DEFAULT_BITRATE, **kw: object
) -> can.BusABC:
    """Open a python-can bus; bitrate in bit/s (nominal: socketcan takes it from `ip link`).

    interface: "virtual" (channel: any name, in-process only), "socketcan" (channel: e.g.
    "vcan0", must exist and be up) or "udp_multicast" (channel: IPv4 group, default
    239.74.163.2; TTL 1 unless hop_limit is given). Extra keywords go to can.Bus.
    Raises ValueError for bad arguments, ChannelNotFoundError for a missing socketcan device,
    ImportError when udp_multicast lacks its msgpack dependency.
    """
    if interface not in SUPPORTED_INTERFACES:
        raise ValueError(
            f"interface: {interface!r} is not supported; "
            f"use one of {', '.join(SUPPORTED_INTERFACES)}"
        )
    if isinstance(bitrate, bool) or not isinstance(bitrate, numbers.Integral) or bitrate <= 0:
        raise ValueError(f"bitrate: expected a positive integer in bit/s, got {bitrate!r}")
    if kw.pop("fd", False):
        raise ValueError("fd: the AWOISV link uses classic CAN frames only")
    if interface == "udp_multicast":
        channel = DEFAULT_UDP_GROUP if channel is None else channel
        _check_udp_group(channel)
        if importlib.util.find_spec("msgpack") is None:
            raise ImportError(
                "udp_multicast needs the msgpack package: pip install msgpack "
                "(Debian/Ubuntu: apt install python3-msgpack)"
            )
        kw.setdefault("hop_limit", 1)
        kw["fd"] = False
    elif not isinstance(channel, str) or not channel:
        raise ValueError(f"channel: {interface} needs a channel name, got {channel!r}")
    elif interface == "socketcan":
        _check_socketcan_channel(channel, bitrate)
    return can.Bus(interface=interface, channel=channel, bitrate=int(bitrate), **kw)
