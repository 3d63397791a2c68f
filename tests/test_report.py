"""robonaldo report on synthetic results, and its bad inputs."""

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from robonaldo.report import ReportError, aggregate, find_runs, make_report, real_world_table, registry, table1


def fake_run(root: Path, name: str, row: str, regime: str, seed: int, rng, stage=2, extra_cfg=None) -> Path:
    d = root / name
    (d / ".hydra").mkdir(parents=True)
    n = 64
    df = pd.DataFrame({"success_05": rng.random(n) < 0.3, "success_10": rng.random(n) < 0.6,
                       "shot_error": rng.uniform(0.2, 2, n), "peak_speed": rng.uniform(5, 15, n),
                       "peak_speed_post": rng.uniform(5, 15, n), "contact": rng.random(n) < 0.8,
                       "alive": rng.random(n) < 0.95, "target_y": rng.uniform(-4, 4, n),
                       "target_z": rng.uniform(0, 2, n), "failure": "ok"})
    df.to_parquet(d / "episodes.parquet")
    summary = {"experiment": row, "regime": regime, "stage": stage, "seed": seed,
               **{m: float(df[m].mean() * (100 if m in ("success_05", "success_10", "contact", "alive") else 1))
                  for m in ("success_05", "success_10", "shot_error", "peak_speed", "contact", "alive")}}
    (d / "summary.json").write_text(json.dumps(summary))
    cfg = {"seed": seed, "checkpoint": f"ckpt{seed}.pt", "regime": {"name": regime}, "stage": {"id": stage}}
    cfg.update(extra_cfg or {})
    (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    return d


def test_registry_has_the_papers_14_result_rows_in_order():
    reg = registry()
    assert len(reg) == 17  # 17 table rows, 14 named entries (PPO/AMP/PAiD appear in both regimes)
    assert reg[0]["row"] == "ppo_free_kick" and reg[4]["row"] == "stage2_free_kick" and reg[-1]["row"] == "hdmi_reward"
    assert reg[4]["paper"]["shot_error"] == 0.899 and reg[4]["paper"]["peak_speed"] == 14.792
    assert sum(r["implemented"] for r in reg) == 3


def test_table1_layout_bold_and_missing_rows(tmp_path):
    rng = np.random.default_rng(0)
    for s in range(3):
        fake_run(tmp_path, f"s2_{s}", "stage2_free_kick", "free_kick", s, rng)
        fake_run(tmp_path, f"s1_{s}", "stage1_free_kick", "free_kick", s, rng, stage=1)
    agg = aggregate(find_runs([str(tmp_path)]))
    assert agg.loc["stage2_free_kick", ("n", "")] == 3
    tex, missing = table1(agg)
    assert "ppo_free_kick" in missing and "stage2_free_kick" not in missing
    assert tex.index("Main comparison: free-kick") < tex.index("Main comparison: moving") < tex.index("interaction reward")
    line = next(l for l in tex.splitlines() if l.startswith(r"\quad \method{} stage~2"))
    ours = agg.loc["stage2_free_kick", ("mean", "shot_error")] < agg.loc["stage1_free_kick", ("mean", "shot_error")]
    cells = line.split("&")
    assert ("boldmath" in cells[4]) == ours  # shot error column: bold only if the lower of the section
    assert tex.count("--") >= 6 * len(missing)


def test_report_writes_tex_heatmaps_and_compiles(tmp_path):
    rng = np.random.default_rng(1)
    runs = tmp_path / "runs"
    for s in range(2):
        fake_run(runs, f"a{s}", "stage2_free_kick", "free_kick", s, rng)
        fake_run(runs, f"b{s}", "stage2_zero_shot_moving", "moving", s, rng)
    out = tmp_path / "rep"
    result = make_report([str(runs / "**")], out)
    assert set(result["rows_with_results"]) == {"stage2_free_kick", "stage2_zero_shot_moving"}
    for f in ("table1.tex", "report.tex", "paper_comparison.csv", "heatmaps_stage2_free_kick.png",
              "heatmaps_stage2_free_kick.pdf", "real_world_format.csv"):
        assert (out / f).exists(), f
    comp = pd.read_csv(out / "paper_comparison.csv")
    row = comp[(comp.row == "stage2_free_kick") & (comp.metric == "shot_error")].iloc[0]
    assert row.paper == 0.899 and row.difference == pytest.approx(row.ours - 0.899)
    if shutil.which("pdflatex"):
        assert (out / "report.pdf").exists()
    else:
        assert "not compiled" in result["latex"]


def test_bad_inputs_give_clear_errors(tmp_path):
    with pytest.raises(ReportError, match="no results"):
        find_runs([str(tmp_path / "nothing")])
    rng = np.random.default_rng(2)
    fake_run(tmp_path, "x0", "stage2_free_kick", "free_kick", 0, rng)
    fake_run(tmp_path, "x1", "stage2_free_kick", "free_kick", 1, rng, extra_cfg={"dr": {"enabled": False}})
    with pytest.raises(ReportError, match="mixes results of different configs.*dr"):
        aggregate(find_runs([str(tmp_path)]))
    (tmp_path / "x1" / "summary.json").unlink()
    p = tmp_path / "x0" / "episodes.parquet"
    p.write_bytes(p.read_bytes()[:100])
    with pytest.raises(ReportError, match="cannot be read"):
        make_report([str(tmp_path)], tmp_path / "out")


def test_real_world_table_counts_valid_launches():
    trials = pd.DataFrame({"target_y": [3.0, 0.0, 0.0, -3.0], "contact": [True, True, False, True],
                           "alive": [True, True, True, False], "shot_error": [0.4, 0.9, 4.0, 1.5],
                           "peak_speed_post": [8.0, 6.0, 0.0, 0.5]})
    t = real_world_table(trials, launch_speed=1.0, width=8.0)
    assert t.loc["Overall", "n_total"] == 4 and t.loc["Overall", "n_valid"] == 2
    assert t.loc["Overall", "success_05"] == 50.0 and t.loc["Overall", "success_10"] == 100.0
    assert t.loc["Overall", "contact"] == 75.0 and t.loc["Overall", "alive"] == 75.0
    assert t.loc["Left", "n_total"] == 1 and t.loc["Right", "n_valid"] == 0
