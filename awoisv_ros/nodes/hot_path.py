"""The per-cycle speed tricks of the 50 Hz chain in one place, each with its contract and guard.

1. Refilled messages. path_preprocessor (reference horizon), mpc_solver (speed, steer
   commands) and wheel_angles (wheel command) refill one message object per topic instead of
   building a new one each cycle.
   Contract: nobody else holds the object when it is refilled. Guard: `reusable(msg)` hands the
   object back for refilling only when the publishing node's attribute is its only holder
   (reference count); if a subscriber kept it (an in-process callback that stored the message,
   or a delayed publish still holding it) the node builds a new message instead and counts the
   event in `REFILL_SKIPPED`, so a kept message is never changed under its holder.
2. Intra-process hand-over and deferred DDS publishing (nodes/intra_process.py): in a composed
   process the chain's callbacks get the publisher's message object and run before any DDS
   serialisation. Contract: callbacks do not modify the message (guard 1 covers keeping it).
3. The garbage collector: automatic collections are held back while a chain runs
   (intra_process.batch) and the start-up objects are frozen once (`freeze_startup_objects`,
   called by runtime.spin when the nodes are ready), so collections in the loop are short.
4. The casadi evaluation buffers of control.prediction_model.FrenetModel (f, linearize_point and
   linearize_affine write into preallocated arrays). Contract: one thread per model; guard: a call
   from a second thread raises RuntimeError instead of corrupting the other thread's numbers.
5. The controller's preparation phase (control/ltvmpc.py, LtvMpc.prepare): mpc_solver calls
   `controller.prepare()` after publishing a step's commands (in a composed process, after the
   chain's CAN frames), so the next step's linearisation, ZOH, QP matrix and bookkeeping (with
   the Kalman gain of its correction and its linearisation input) are off the critical path.
   Contract: the prepared linearisation belongs to the next step. Guard: a step uses it only
   within `prepare_tolerance` of its own point, else linearises itself.
"""
from __future__ import annotations

import gc
import sys

REFILL_SKIPPED = [0]   # messages built anew because a subscriber still held the previous one
_HOLDERS = 3           # sys.getrefcount's own argument, the caller's argument, the node's attribute


def reusable(msg):
    """`msg` when only its publishing node holds it (safe to refill in place), else None (the
    caller builds a new message; counted in REFILL_SKIPPED)."""
    if msg is None:
        return None
    if sys.getrefcount(msg) > _HOLDERS:
        REFILL_SKIPPED[0] += 1
        return None
    return msg


def freeze_startup_objects() -> None:
    """Collect once and move every surviving start-up object out of the collector's generations."""
    gc.collect()
    gc.freeze()
