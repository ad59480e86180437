"""Launch-less process manager for the HIL run, and clean-up of Fast DDS shared-memory files.

Each node runs in its own session (a terminal Ctrl-C reaches only the runner, which stops the
nodes in order) with PR_SET_PDEATHSIG = SIGTERM, so a runner that dies takes its nodes with it
(no orphans). `stop` sends SIGINT, then SIGTERM, then SIGKILL, each after a grace period.
Fast DDS leaves /dev/shm/fastrtps_* segments behind when a process is killed: `ShmTracker`
records the segments our processes map while they run and, after they exited, removes those
(and their lock companions) that no live process still uses. It also keeps that record, with the
runner's and the nodes' process ids, in a registry file (RUN_REGISTRY/<pid>.json, atomically
replaced on each change), so that a runner killed with SIGKILL leaves what the next start needs:
`clean_dead_runs` removes the files of runs whose processes are all dead (never a file any live
process maps or holds open: other programs run DDS on the same machine) and marks their
hil_summary.json 'aborted'.
"""
from __future__ import annotations

import ctypes
import fcntl
import json
import os
import signal
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

SHM_DIR = Path("/dev/shm")
RUN_REGISTRY = Path(tempfile.gettempdir()) / "awoisv_hil_runs"
_PR_SET_PDEATHSIG = 1
_CLONE_NEWNET = 0x40000000
_LIBC = ctypes.CDLL(None, use_errno=True)


def die_with_parent() -> None:
    """SIGTERM to the calling process when its parent thread exits (PR_SET_PDEATHSIG)."""
    _LIBC.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _netns_call(name: str, *args) -> None:
    if getattr(_LIBC, name)(*args) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"{name}: {os.strerror(err)}")


def new_netns() -> None:
    """Move the calling process into a new network namespace (needs CAP_SYS_ADMIN, as `unshare --net`)."""
    _netns_call("unshare", _CLONE_NEWNET)


def enter_netns(path: str) -> None:
    """Move the calling thread into the network namespace at `path` (e.g. /proc/PID/ns/net)."""
    fd = os.open(path, os.O_RDONLY)
    try:
        _netns_call("setns", fd, _CLONE_NEWNET)
    finally:
        os.close(fd)


def _child_setup(niceness: int = 0, rt_priority: int = 0, netns: str | None = None) -> None:
    die_with_parent()
    if netns:   # another host's network namespace (hil/two_hosts.py); a failure fails the start
        enter_netns(netns)
    if niceness:
        try:
            os.nice(niceness)
        except OSError:  # raising the priority needs CAP_SYS_NICE: run at the normal priority
            pass
    if rt_priority:
        try:   # before exec: every thread the node creates (DDS included) inherits the policy
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(rt_priority))
        except OSError:  # needs CAP_SYS_NICE or an RLIMIT_RTPRIO: the parent reports what it got
            pass


def scheduling(pid: int) -> str:
    """'SCHED_FIFO <priority>' or 'normal' for a running process (its main thread)."""
    try:
        if os.sched_getscheduler(pid) == os.SCHED_FIFO:
            return f"SCHED_FIFO {os.sched_getparam(pid).sched_priority}"
    except OSError:
        return "unknown"
    return "normal"


@dataclass
class Managed:
    name: str
    argv: list
    log: Path
    popen: subprocess.Popen
    expected_exit: bool = False

    @property
    def pid(self) -> int:
        return self.popen.pid


@dataclass
class ProcessGroup:
    """Start, watch and stop the HIL processes."""

    env: dict
    log_dir: Path
    niceness: int = 0          # nice increment of the children (< 0 needs CAP_SYS_NICE)
    procs: dict = field(default_factory=dict)

    def start(self, name: str, argv: list, extra_niceness: int = 0, rt_priority: int = 0,
              netns: str | None = None, env: dict | None = None) -> Managed:
        """Start `argv` as process `name` at nice increment niceness + extra_niceness, or with the
        real-time policy SCHED_FIFO at `rt_priority` (1-99; 0: normal scheduling) if permitted; in
        network namespace `netns` (a path, None: this one) with `env` (None: the group's)."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log = self.log_dir / f"{name}.log"
        niceness = self.niceness + extra_niceness
        with open(log, "wb") as fh:
            popen = subprocess.Popen(argv, stdout=fh, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     env=self.env if env is None else env, start_new_session=True,
                                     preexec_fn=lambda: _child_setup(niceness, rt_priority, netns))
        proc = Managed(name, list(argv), log, popen)
        self.procs[name] = proc
        return proc

    def exited(self) -> dict:
        """name -> return code of every process that has exited."""
        return {n: p.popen.returncode for n, p in self.procs.items() if p.popen.poll() is not None}

    def pids(self) -> list[int]:
        return [p.pid for p in self.procs.values() if p.popen.poll() is None]

    def cpu_seconds(self) -> dict:
        """name -> user + system CPU time (s) of each running process."""
        tick = os.sysconf("SC_CLK_TCK")
        out = {}
        for name, proc in self.procs.items():
            try:
                fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            out[name] = (int(fields[11]) + int(fields[12])) / tick
        return out

    def stop(self, order, grace: float = 5.0) -> dict:
        """Stop the named processes one after the other (SIGINT, SIGTERM, SIGKILL); return codes."""
        codes = {}
        for name in order:
            proc = self.procs.get(name)
            if proc is None:
                continue
            proc.expected_exit = True
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
                if proc.popen.poll() is not None:
                    break
                try:
                    proc.popen.send_signal(sig)
                except ProcessLookupError:
                    break
                try:
                    proc.popen.wait(timeout=grace)
                except subprocess.TimeoutExpired:
                    continue
            codes[name] = proc.popen.wait()
        return codes


def _mapped_shm(pid: int) -> set[str]:
    """Names of the /dev/shm files process `pid` maps or holds open (not those already unlinked)."""
    names = set()
    try:
        with open(f"/proc/{pid}/maps") as fh:
            for line in fh:
                i = line.find(str(SHM_DIR) + "/")
                if i >= 0 and not line.rstrip().endswith("(deleted)"):
                    names.add(Path(line[i:].split()[0]).name)
    except OSError:
        pass
    try:
        for fd in os.listdir(f"/proc/{pid}/fd"):
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if target.startswith(str(SHM_DIR) + "/") and not target.endswith(" (deleted)"):
                names.add(Path(target).name)
    except OSError:
        pass
    return names


def _in_use() -> set[str]:
    used = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            used |= _mapped_shm(int(entry))
    return used


def _lock_held(name: str) -> bool:
    """Some live process holds the flock of /dev/shm/`name`: Fast DDS keeps the `_el` file of each
    segment and port locked while its owner lives (a check that does not depend on /proc)."""
    try:
        fd = os.open(SHM_DIR / name, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def write_json_atomic(path: Path, data) -> None:
    """Write `data` as JSON to `path` through a temporary file and a rename (never half-written)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(json.dumps(data, indent=2, default=str))
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


def process_start(pid: int) -> int | None:
    """Start time of process `pid` (clock ticks since boot; tells a reused pid apart), None if gone."""
    try:
        return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        return None


def _alive(pid: int, start) -> bool:
    """Process `pid` started at `start` still runs (a zombie, unreaped, does not)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return start is not None and fields[0] not in ("Z", "X") and int(fields[19]) == start


def _dds_files(pid: int) -> set[str]:
    """The Fast DDS shared-memory files process `pid` maps."""
    return {n for n in _mapped_shm(pid) if "fastrtps" in n or "fast_datasharing" in n}


class ShmTracker:
    """Fast DDS shared-memory files used by our processes (observed while they run); with a
    `registry` file, the record survives the runner (see the module doc)."""

    def __init__(self, registry: Path | None = None, run_dir: Path | None = None):
        self.seen: set[str] = set()
        self.registry, self.run_dir = registry, run_dir
        self._pids: dict[int, int | None] = {}
        self._saved: tuple = ()

    def observe(self, pids) -> None:
        for pid in pids:
            self._pids.setdefault(pid, process_start(pid))
            self.seen |= _dds_files(pid)
        self._save()

    def observe_runner(self) -> None:
        """The runner's own files (its monitor's participant): a SIGKILLed runner leaves them too."""
        self.seen |= _dds_files(os.getpid())
        self._save()

    def _save(self) -> None:
        state = (frozenset(self.seen), frozenset(self._pids))
        if self.registry is None or state == self._saved:
            return
        self.registry.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(self.registry, {
            "runner": [os.getpid(), process_start(os.getpid())], "run_dir": str(self.run_dir or ""),
            "pids": [[p, t] for p, t in sorted(self._pids.items())], "shm": sorted(self.seen)})
        self._saved = state

    def forget(self) -> None:
        """The run ended and cleaned up: drop its registry file."""
        if self.registry is not None:
            self.registry.unlink(missing_ok=True)

    @staticmethod
    def _group(name: str) -> tuple[str, ...]:
        """A segment and its companions: lock file (_el) and named semaphore (sem.*_mutex)."""
        base = name[len("sem."):] if name.startswith("sem.") else name
        base = base.removesuffix("_mutex").removesuffix("_el")
        return base, base + "_el", "sem." + base + "_mutex"

    def candidates(self) -> set[str]:
        return {n for seen in self.seen for n in self._group(seen)}

    def cleanup(self) -> list[str]:
        """Remove our files whose group no live process maps, holds open or holds the lock of;
        return their names."""
        used = _in_use()
        removed = []
        for group in sorted({self._group(n) for n in self.seen}):
            if used.intersection(group) or _lock_held(group[1]):
                continue
            for name in group:
                try:
                    (SHM_DIR / name).unlink()
                    removed.append(name)
                except FileNotFoundError:
                    continue
        return sorted(removed)


def clean_dead_runs(registry_dir: Path = RUN_REGISTRY) -> list[str]:
    """Remove the shared-memory files of earlier runs whose runner and node processes are all dead
    (files some live process uses stay), mark their summaries 'aborted'; return the removed names."""
    removed = []
    for entry in sorted(registry_dir.glob("*.json")) if registry_dir.is_dir() else []:
        try:
            record = json.loads(entry.read_text())
            pids = [tuple(record["runner"]), *(tuple(p) for p in record["pids"])]
        except (OSError, ValueError, KeyError, TypeError):
            continue   # being written or not ours: leave it
        if any(_alive(pid, start) for pid, start in pids):
            continue   # a live run (or a node that outlived its runner): not dead
        tracker = ShmTracker()
        tracker.seen = set(record.get("shm", []))
        removed += tracker.cleanup()
        summary = Path(record.get("run_dir") or "/nonexistent") / "hil_summary.json"
        try:
            data = json.loads(summary.read_text())
            if data.get("status") == "running":
                data.update(status="aborted", failure="the runner died before the end of the run "
                            "(found by a later awoisv-hil start)")
                write_json_atomic(summary, data)
        except (OSError, ValueError, AttributeError):
            pass
        entry.unlink(missing_ok=True)
    return sorted(removed)
