"""The nodes' bounded stats log: keeps pairs in order, stops at its capacity and counts the rest."""
from awoisv_ros.nodes.sample_log import SampleLog


def test_pairs_are_kept_in_order_up_to_the_capacity():
    log = SampleLog(3)
    for k in range(5):
        log.add(10**18 + k, k * 7)
    assert len(log) == 3 and log.dropped == 2
    assert log.column(0).tolist() == [10**18, 10**18 + 1, 10**18 + 2]
    assert log.column(1).tolist() == [0, 7, 14]
