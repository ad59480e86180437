"""The nodes' bounded stats log: keeps pairs in order, stops at its capacity and counts the rest."""
from awoisv_ros.nodes.sample_log import SampleLog


def test_pairs_are_kept_in_order_up_to_the_capacity():
    log = SampleLog(3)
    for k in range(5):
        log.add(10**18 + k, k * 7)
    assert len(log) == 3 and log.dropped == 2
    assert log.column(0).tolist() == [10**18, 10**18 + 1, 10**18 + 2]
    assert log.column(1).tolist() == [0, 7, 14]


def _rss_bytes() -> int:
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * 4096


def test_the_log_is_resident_from_the_start_and_does_not_grow_as_it_fills():
    before = _rss_bytes()
    log = SampleLog(1_000_000)            # 16 MB
    built = _rss_bytes()
    for k in range(200_000):              # 3.2 MB of samples
        log.add(k, k)
    assert built - before >= 15_000_000, "pages not touched at construction"
    assert _rss_bytes() - built < 1_000_000, "the log grew the resident set as it filled"
