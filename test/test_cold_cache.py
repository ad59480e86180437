"""benchmarks.cold_cache at reduced size: every piece is timed cold and warm (outputs only, no timing asserted)."""
import json

from benchmarks import cold_cache


def test_every_piece_reports_a_cold_and_a_warm_time(tmp_path, capsys):
    assert cold_cache.main(["--steps", "40", "--out", str(tmp_path)]) == 0
    result = json.loads((tmp_path / cold_cache.RESULT_FILE).read_text())
    assert result["steps"] == 40
    assert set(result["pieces"]) == {"numpy.linalg.inv (5x5)", "lapack_inverse (5x5)", "filter update",
                                     "zoh (two step lengths)", "scipy.linalg.expm (same)",
                                     "ft-ltvmpc step"}
    for figures in result["pieces"].values():
        assert figures["cold_us"] > 0 and figures["warm_us"] > 0
    assert "ft-ltvmpc step" in capsys.readouterr().out
