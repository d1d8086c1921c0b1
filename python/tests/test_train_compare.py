"""The comparison report: its metrics and a tiny end-to-end run."""

from __future__ import annotations

import csv

from m2acd import compare

import test_agents_standin as standin


def ev(*rates):
    return [{"env_steps": 100 * (i + 1), "success_rate": r} for i, r in enumerate(rates)]


def test_steps_to_and_mutation():
    assert compare.steps_to(ev(0.1, 0.96, 0.9, 1.0), 0.95) == 200
    assert compare.steps_to(ev(0.1, 0.5), 0.95) is None
    assert compare.mutation(ev(0.5, 1.0, 0.95, 1.0)) is False  # a 5-point dip is no mutation
    assert compare.mutation(ev(1.0, 0.85)) is True
    assert compare.mutation(ev(0.5, 0.99)) is None  # never reached 100 %


def test_compare_writes_csv_table_and_plots(tmp_path):
    out = tmp_path / "report"
    rc = compare.main(["--algos", "td3", "m2acd", "--seeds", "0", "--steps", "300", "--eval-interval", "150",
                       "--eval-episodes", "6", "--num-envs", "2", "--jobs", "1", "--env-id", standin.FULL_ID,
                       "--out", str(out)])
    assert rc == 0
    rows = list(csv.DictReader(open(out / "summary.csv")))
    assert {(r["algo"], r["reward"]) for r in rows} == {("td3", "tsr"), ("m2acd", "tsr"), ("m2acd", "dense")}
    curves = list(csv.DictReader(open(out / "curves.csv")))
    assert len(curves) == 3 * 2
    for f in ("fig8_9_success.png", "fig8_9_return.png", "tsr_vs_dense.png", "table4.md"):
        assert (out / f).stat().st_size > 0
    assert "| m2acd | dense |" in (out / "table4.md").read_text()
    import m2acd._native as native

    if hasattr(native, "nurbs_smooth_keypoints"):  # Fig. 12-13 needs the NURBS bindings
        import json

        metrics = json.loads((out / "smoothness.json").read_text())
        assert len(metrics) == 4 and all("g1_raw" in m for m in metrics)
        assert (out / "fig12_13_smoothness.png").stat().st_size > 0
