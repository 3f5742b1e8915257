"""The Monai Valley error measures (engine.validation.monai) on the laboratory record itself,
on shifted and scaled copies of it, and on a hand-made inundation grid."""

from pathlib import Path

import h5py
import numpy as np
import pytest

from engine.validation import monai

VALIDATION = Path(__file__).resolve().parents[3] / "shared" / "validation"


def test_record_against_itself_and_shifted_scaled_copies() -> None:
    t, gauges = monai.measured_gauges(VALIDATION)
    ch9 = gauges["ch9"]
    assert ch9.max() == pytest.approx(0.04535)  # 4.535 cm in the file
    same = monai.gauge_errors(t, ch9, t, ch9)
    assert (same["peak_error"], same["peak_time_error"], same["rms"]) == (0.0, 0.0, 0.0)
    assert same["peak_time_obs"] == pytest.approx(16.85)
    late = monai.gauge_errors(t + 0.5, ch9, t, ch9)
    assert late["peak_time_error"] == pytest.approx(0.5)
    assert late["peak_error"] == pytest.approx(0.0)
    assert late["rms"] > 0.002
    high = monai.gauge_errors(t, 1.1 * ch9, t, ch9)
    assert high["peak_error"] == pytest.approx(0.1)
    window = (t >= 10) & (t <= 25)
    assert high["rms"] == pytest.approx(0.1 * np.sqrt(np.mean(ch9[window] ** 2)))


def test_a_run_that_stops_early_is_measured_over_what_it_covers() -> None:
    t, gauges = monai.measured_gauges(VALIDATION)
    short = t <= 15.0
    e = monai.gauge_errors(t[short], gauges["ch5"][short], t, gauges["ch5"])
    assert e["window_end"] == 15.0 and e["rms"] == 0.0
    with pytest.raises(ValueError, match="before the window"):
        monai.gauge_errors(t[t <= 5], gauges["ch5"][t <= 5], t, gauges["ch5"])


def test_observed_runup_points() -> None:
    points = monai.observed_runup(VALIDATION)
    assert [(p["x"], p["y"]) for p in points] == [(5.1575, 1.88), (5.03, 2.2062),
                                                   (4.9975, 2.32)]
    assert (min(points[0]["runup"]), max(points[0]["runup"])) == (0.08, 0.1)


def test_runup_is_the_highest_wet_ground_near_the_point(tmp_path: Path) -> None:
    x = np.arange(4.9, 5.4, 0.05)
    y = np.arange(1.6, 2.2, 0.05)
    xx, yy = np.meshgrid(x, y)
    ground = 0.2 * (xx - 4.9)  # rising landward
    depth = np.where(xx < 5.175, 0.01, 0.0)  # wet up to x = 5.15
    depth[yy > 2.1] = 0.05  # wet high ground, but beyond the radius
    with h5py.File(tmp_path / "result.h5", "w") as f:
        g = f.create_group("inundation")
        g["x"], g["y"], g["terrain"], g["max_depth"] = x, y, ground, depth
    r = monai.runup_near(tmp_path / "result.h5")
    assert r["runup"] == pytest.approx(0.2 * 0.25)
    assert r["x"] == pytest.approx(5.15) and r["cell"] == pytest.approx(0.05)
    assert monai.runup_near(tmp_path / "result.h5", point=(5.35, 1.65), radius=0.01) == {
        "runup": None, "cell": pytest.approx(0.05)}
