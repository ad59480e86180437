"""The nodes' bounded stats log: keeps pairs in order, stops at its capacity and counts the rest."""
import json
import subprocess
import sys
from pathlib import Path

from awoisv_ros.nodes.sample_log import SampleLog

ROOT = Path(__file__).resolve().parents[1]


def test_pairs_are_kept_in_order_up_to_the_capacity():
    log = SampleLog(3)
    for k in range(5):
        log.add(10**18 + k, k * 7)
    assert len(log) == 3 and log.dropped == 2
    assert log.column(0).tolist() == [10**18, 10**18 + 1, 10**18 + 2]
    assert log.column(1).tolist() == [0, 7, 14]


# Run in a fresh interpreter: in the suite's own process the allocator may hand back pages that an
# earlier test left resident, and then neither the resident set nor the page faults say anything.
_PROBE = """
import json, resource
from pathlib import Path
import awoisv_ros
assert Path(awoisv_ros.__file__).resolve().is_relative_to(Path.cwd()), awoisv_ros.__file__
from awoisv_ros.nodes.sample_log import SampleLog
def rss():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * resource.getpagesize()
def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
before = rss()
log = SampleLog(1_000_000)                   # 16 MB
built, faults_built = rss(), faults()
for k in range(200_000):                     # 3.2 MB of samples
    log.add(k, k)
print(json.dumps({"construct": built - before, "fill_rss": rss() - built,
                  "fill_faults": faults() - faults_built, "page": resource.getpagesize()}))
"""


def test_the_log_is_resident_from_the_start_and_does_not_fault_as_it_fills():
    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    probe = json.loads(out.stdout)
    assert probe["construct"] >= 15_000_000, f"pages not touched at construction: {probe}"
    assert probe["fill_rss"] < 1_000_000, f"the log grew the resident set as it filled: {probe}"
    # 3.2 MB is 781 pages of 4 KiB (49 of 64 KiB): a pre-faulted log takes about one fault
    assert probe["fill_faults"] < 3_200_000 // probe["page"] // 8, f"filling the log faulted pages in: {probe}"
