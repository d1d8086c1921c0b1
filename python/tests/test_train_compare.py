"""The comparison report: its metrics and a tiny end-to-end run."""

from __future__ import annotations

import csv
import json
import statistics
import struct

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
    # summary.csv is what curves.csv says: recomputed here from the evaluations themselves
    for r in rows:
        ev_run = [c for c in curves if (c["algo"], c["reward"], c["seed"]) == (r["algo"], r["reward"], r["seed"])]
        rates = [(int(c["env_steps"]), float(c["success_rate"])) for c in ev_run]
        assert [s for s, _ in rates] == [150, 300]
        assert float(r["final_success"]) == rates[-1][1]
        first95 = next((s for s, v in rates if v >= 0.95), None)
        assert (r["steps_to_95"] or None) == (str(first95) if first95 is not None else None)
    # table4.md's medians are the summary's
    table = (out / "table4.md").read_text().splitlines()
    for algo, reward in {(r["algo"], r["reward"]) for r in rows}:
        line = next(l for l in table if l.startswith(f"| {algo} | {reward} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        finals = [float(r["final_success"]) for r in rows if (r["algo"], r["reward"]) == (algo, reward)]
        assert cells[2] == str(len(finals)) and float(cells[4]) == round(statistics.median(finals), 3)
    # the figures are real PNG images of a plausible size
    for f in ("fig8_9_success.png", "fig8_9_return.png", "tsr_vs_dense.png", "fig12_13_smoothness.png"):
        head = (out / f).read_bytes()[:24]
        assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", f
        width, height = struct.unpack(">II", head[16:24])
        assert width >= 300 and height >= 200, (f, width, height)
    # Fig. 12-13: the NURBS bindings are part of the module (no silent skip); four planned paths.
    # (That smoothing lowers G1 is a claim about trained paths, tested in test_nurbs / plan_cli;
    # this 300-step policy's paths are too short and erratic for it.)
    metrics = json.loads((out / "smoothness.json").read_text())
    assert len(metrics) == 4 and all(m["samples"] >= 2 and m["g0_max_gap"] < 1e-9 for m in metrics)
