"""CPU wake-up latency request for real-time runs (Linux PM QoS, /dev/cpu_dma_latency).

While the file is held open with a value of 0 us, the kernel keeps idle CPUs out of deep idle
states (on this VM: the haltpoll driver polls instead of halting), the standard tuning of
low-latency loops (cyclictest, tuned's latency-performance profile). Measured here: an
FT-LTVMPC step that follows 15 ms of sleep took 3.4 ms (median) without it and 2.3 ms with it
(1.4 ms back to back in the same experiment). Opening the file needs root; without it the run goes on at the normal
latency and the summary says so.
"""
from __future__ import annotations

import os
import struct
from contextlib import contextmanager

DEVICE = "/dev/cpu_dma_latency"


@contextmanager
def low_latency(enabled: bool = True, device: str = DEVICE):
    """Hold a 0 us wake-up latency request for the duration of the block. Yields a status string:
    'held', 'off' or why it could not be taken."""
    if not enabled:
        yield "off"
        return
    try:
        fd = os.open(device, os.O_WRONLY)
    except OSError as exc:
        yield f"unavailable ({exc.strerror}: {device})"
        return
    try:
        try:
            os.write(fd, struct.pack("i", 0))
        except OSError as exc:
            yield f"unavailable ({exc.strerror}: writing {device})"
            return
        yield "held"
    finally:
        os.close(fd)
