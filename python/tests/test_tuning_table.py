"""benches/tuning_table.py: default runs read at the sweep's evaluation interval, the table's best."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benches" / "tuning_table.py"


def _module():
    spec = importlib.util.spec_from_file_location("tuning_table", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _evals(steps_and_success):
    return [{"env_steps": s, "success_rate": r} for s, r in steps_and_success]


def test_a_500_interval_run_is_read_at_the_evaluations_of_a_1000_interval_run():
    tt = _module()
    ev = _evals([(500, 0.0), (1001, 0.1), (1502, 0.5), (2000, 0.9), (2503, 0.95), (3002, 0.97), (3501, 0.9),
                 (4003, 0.96), (4500, 0.99), (5001, 0.98)])
    got = tt.at_interval(ev, 1000)
    assert [e["env_steps"] for e in got] == [1001, 2000, 3002, 4003, 5001]
    st = tt.row_stats({0: got})
    # 2,503 reached 95 % at the 500 grain; at the 1,000 grain the first such evaluation is 3,002
    assert st["s95"][0] == 3002 and st["final"][0] == 0.98
    assert abs(st["auc"][0] - (0.1 + 0.9 + 0.97 + 0.96 + 0.98) / 5) < 1e-12


def _write(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj))


def test_the_table_marks_the_configuration_with_the_best_median_final_success(tmp_path):
    tt = _module()
    sweeps, defaults = tmp_path / "tune", tmp_path / "runs"
    finals = {0: {(1e-3,): 0.90, (2e-3,): 0.97}, 1: {(1e-3,): 0.95, (2e-3,): 0.93}, 2: {(1e-3,): 0.91, (2e-3,): 0.96}}
    for seed, rows in finals.items():
        trials = [{"name": f"trial-{i:03d}", "values": {"actor_lr": k[0]}} for i, k in enumerate(rows)]
        _write(sweeps / f"td3-s{seed}" / "sweep.json", {"space": {"actor_lr": {"choice": [1e-3, 2e-3]}},
                                                        "eval_interval": 1000, "trials": trials})
        for t, (k, fin) in zip(trials, rows.items()):
            _write(sweeps / f"td3-s{seed}" / "runs" / t["name"] / "result.json",
                   {"evals": _evals([(1000, 0.5), (2000, fin)])})
        _write(defaults / f"td3-tsr-s{seed}" / "result.json",
               {"evals": _evals([(500, 0.0), (1001, 0.5), (1500, 0.99), (2002, 0.80)])})
    lines = tt.table(sweeps, defaults, ["td3"], [0, 1, 2])
    assert lines[0].startswith("| Algorithm | actor_lr | Seeds")
    best = [ln for ln in lines if "**best**" in ln]
    # medians: 1e-3 0.91, 2e-3 0.96, defaults 0.80 (read at 1,001 and 2,002: the 0.99 at 1,500 is skipped)
    assert len(best) == 1 and "| 0.002 |" in best[0] and "(0.96)" in best[0]
    default = next(ln for ln in lines if "(shared defaults)" in ln)
    assert "0.80 / 0.80 / 0.80 (0.80)" in default and "never" in default
