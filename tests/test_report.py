"""robonaldo report on synthetic results: placement by lineage, pooling of eval seeds, the std over training
seeds, and its bad inputs."""

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from robonaldo.core.chain import chain_key
from robonaldo.lineage.experiments import is_implemented, table_rows
from robonaldo.results.report import ReportError, aggregate, comparison, find_results, make_report, place, table1
from robonaldo.results.report_tables import real_world_latex, real_world_rows, related_work_latex

METRICS = ("success_05", "success_10", "shot_error", "peak_speed", "contact", "alive")


def chain(*stages, training="t0", method="robonaldo", ablation="none"):
    return [{"stage": s, "method": method, "ablation": ablation, "seed": 0, "run": f"{training}/s{s}"}
            for s in stages]


def episodes(rng, n=64, shot_error=None) -> pd.DataFrame:
    return pd.DataFrame({"success_05": rng.random(n) < 0.3, "success_10": rng.random(n) < 0.6,
                         "shot_error": rng.uniform(0.2, 2, n) if shot_error is None else np.full(n, shot_error),
                         "peak_speed": rng.uniform(5, 15, n), "peak_speed_post": rng.uniform(5, 15, n),
                         "contact": rng.random(n) < 0.8, "alive": rng.random(n) < 0.95,
                         "target_y": rng.uniform(-4, 4, n), "target_z": rng.uniform(0, 2, n), "failure": "ok",
                         "direction_cos": np.full(n, np.nan)})


def fake_result(root: Path, name: str, stages, regime: str, rng, training="t0", checkpoint=None, eval_seed=0,
                extra_cfg=None, df=None, lineage=True, controller=None) -> Path:
    """An eval run dir as robonaldo eval writes it: episodes.parquet, summary.json, .hydra/config.yaml."""
    d = root / name
    (d / ".hydra").mkdir(parents=True)
    df = episodes(rng) if df is None else df
    df.to_parquet(d / "episodes.parquet")
    lin = {"run": f"{training}/s{stages[-1]}", "chain": chain(*stages, training=training)} if lineage else None
    summary = {"checkpoint": checkpoint or f"{training}/s{stages[-1]}/model_9.pt", "regime": regime,
               "stage": stages[-1], "seed": eval_seed, "experiment": "none", "lineage": lin, "controller": controller,
               **{m: float(df[m].mean() * (100 if m in ("success_05", "success_10", "contact", "alive") else 1))
                  for m in METRICS}}
    (d / "summary.json").write_text(json.dumps(summary))
    cfg = {"seed": eval_seed, "checkpoint": summary["checkpoint"], "regime": {"name": regime}, "stage": {"id": 1}}
    cfg.update(extra_cfg or {})
    (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    return d


def strict_json(text: str):
    def reject(name):
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=reject)


@pytest.fixture
def settings(cfg):
    return {"settings": cfg.report, "target_area": cfg.scene.target_area}


def test_registry_has_the_papers_17_rows_in_order_as_chains():
    reg = table_rows()
    assert len(reg) == 17  # 17 table rows, 14 named entries (PPO/AMP/PAiD appear in both regimes)
    assert [r.order for r in reg] == list(range(1, 18))
    assert reg[0].row == "ppo_free_kick" and reg[4].row == "stage2_free_kick" and reg[-1].row == "hdmi_reward"
    assert reg[4].paper["shot_error"] == 0.899 and reg[4].paper["peak_speed"] == 14.792
    by = {r.row: r for r in reg}
    assert chain_key(by["stage2_free_kick"].chain) == ((1, "robonaldo", "none"), (2, "robonaldo", "none"))
    assert chain_key(by["stage0_to_2"].chain) == ((2, "robonaldo", "none"),)  # Stage 2 from a random policy
    assert chain_key(by["stage1_to_3"].chain) == ((1, "robonaldo", "none"), (3, "robonaldo", "none"))
    assert chain_key(by["hdmi_reward"].chain)[-1] == (2, "robonaldo", "hdmi_reward")
    # derived from the code's registry, not flags in conf: since the baselines landed, every row
    assert [r.row for r in reg if not is_implemented(r)] == []
    assert chain_key(by["ppo_free_kick"].chain) == ((2, "ppo", "none"),) and by["ppo_free_kick"].chain[0].budget == 2
    assert chain_key(by["paid_moving"].chain) == ((1, "paid", "none"), (3, "paid", "none"))


def test_results_are_placed_by_lineage_and_regime(tmp_path):
    rng = np.random.default_rng(3)
    fake_result(tmp_path, "s2", (1, 2), "free_kick", rng)
    fake_result(tmp_path, "s2_moving", (1, 2), "moving", rng)
    fake_result(tmp_path, "scratch", (2,), "free_kick", rng, training="t1")  # stage.init_from_stage=null
    fake_result(tmp_path, "s1_moving", (1,), "moving", rng)
    fake_result(tmp_path, "old", (2,), "free_kick", rng, lineage=False)
    p = place(find_results([str(tmp_path)]))
    assert {k: [r.path.name for r in v] for k, v in p.rows.items()} == {
        "stage2_free_kick": ["s2"], "stage2_zero_shot_moving": ["s2_moving"], "stage0_to_2": ["scratch"]}
    assert {k: [r.path.name for r in v] for k, v in p.unmatched.items()} == {
        "S1 / moving": ["s1_moving"], "no lineage / free_kick": ["old"]}
    assert "no Table 1 row is chain S1 in regime moving" in p.why["S1 / moving"]


def test_eval_seeds_are_pooled_and_the_std_is_over_training_seeds(tmp_path):
    rng = np.random.default_rng(4)
    # training A, one checkpoint, two eval seeds of 2 and 6 episodes; training B, one eval
    fake_result(tmp_path, "a0", (1, 2), "free_kick", rng, training="A", eval_seed=0, df=episodes(rng, 2, 1.0))
    fake_result(tmp_path, "a1", (1, 2), "free_kick", rng, training="A", eval_seed=1, df=episodes(rng, 6, 3.0))
    fake_result(tmp_path, "b0", (1, 2), "free_kick", rng, training="B", eval_seed=0, df=episodes(rng, 4, 5.0))
    agg = aggregate(place(find_results([str(tmp_path)])).rows)
    row = agg.loc["stage2_free_kick"]
    assert row[("n", "")] == 2  # two training seeds, not three eval runs
    pooled_a = (2 * 1.0 + 6 * 3.0) / 8  # concatenated episodes, not the mean of the two summaries
    assert row[("mean", "shot_error")] == pytest.approx((pooled_a + 5.0) / 2)
    assert row[("std", "shot_error")] == pytest.approx(abs(5.0 - pooled_a) / 2)
    tex, _ = table1(agg)
    line = next(x for x in tex.splitlines() if x.startswith(r"\quad \textbf{\method{} stage~2}"))
    assert line.rstrip(" \\").endswith("& 2") and "std over training seeds" in tex


def test_a_stage3_result_of_another_controller_is_not_the_papers_row(tmp_path):
    rng = np.random.default_rng(6)
    fake_result(tmp_path, "planner", (1, 2, 3), "moving", rng, training="A", controller="heuristic")
    fake_result(tmp_path, "script", (1, 2, 3), "moving", rng, training="B", controller="scripted")
    p = place(find_results([str(tmp_path)]))
    assert [r.path.name for r in p.rows["stage3_moving"]] == ["planner"]
    (name, why), = p.why.items()
    assert "controller=scripted" in why and "heuristic" in why


def test_two_checkpoints_of_one_training_are_refused(tmp_path):
    rng = np.random.default_rng(5)
    fake_result(tmp_path, "early", (1, 2), "free_kick", rng, checkpoint="t0/s2/model_3.pt")
    fake_result(tmp_path, "late", (1, 2), "free_kick", rng, checkpoint="t0/s2/model_9.pt")
    with pytest.raises(ReportError, match="2 checkpoints of one training"):
        aggregate(place(find_results([str(tmp_path)])).rows)


def test_table1_layout_bold_and_missing_rows(tmp_path):
    rng = np.random.default_rng(0)
    for s in range(3):
        fake_result(tmp_path, f"s2_{s}", (1, 2), "free_kick", rng, training=f"seed{s}")
        fake_result(tmp_path, f"s1_{s}", (1,), "free_kick", rng, training=f"seed{s}")
    agg = aggregate(place(find_results([str(tmp_path)])).rows)
    assert agg.loc["stage2_free_kick", ("n", "")] == 3
    tex, missing = table1(agg)
    assert "ppo_free_kick" in missing and "stage2_free_kick" not in missing
    assert tex.index("Main comparison: free-kick") < tex.index("Main comparison: moving") < tex.index("interaction reward")
    line = next(l for l in tex.splitlines() if l.startswith(r"\quad \textbf{\method{} stage~2}"))
    ours = agg.loc["stage2_free_kick", ("mean", "shot_error")] < agg.loc["stage1_free_kick", ("mean", "shot_error")]
    cells = line.split("&")
    assert ("boldmath" in cells[4]) == ours  # shot error column: bold only if the lower of the section
    assert tex.count("--") >= 6 * len(missing)


def test_report_writes_tex_heatmaps_and_compiles(tmp_path, settings):
    rng = np.random.default_rng(1)
    runs = tmp_path / "runs"
    for s in range(2):
        fake_result(runs, f"a{s}", (1, 2), "free_kick", rng, training=f"seed{s}")
        fake_result(runs, f"b{s}", (1, 2), "moving", rng, training=f"seed{s}")
        fake_result(runs, f"c{s}", (1, 2, 3), "moving", rng, training=f"seed{s}")
    out = tmp_path / "rep"
    result = make_report([str(runs / "**")], out, **settings)
    assert result["rows_with_results"] == ["stage2_free_kick", "stage2_zero_shot_moving", "stage3_moving"]
    assert result["unmatched"] == []
    # the appendix heatmap figure in the paper's layout (Stage 2 free-kick, Stage 3 free-kick, Stage 3 moving)
    assert str(out / "heatmaps_paper.png") in result["figures"]
    for f in ("table1.tex", "report.tex", "paper_comparison.csv", "heatmaps_stage2_free_kick.png",
              "heatmaps_stage2_free_kick.pdf", "heatmaps_paper.png", "heatmaps_paper.pdf", "real_world_format.csv"):
        assert (out / f).exists(), f
    comp = pd.read_csv(out / "paper_comparison.csv")
    row = comp[(comp.row == "stage2_free_kick") & (comp.metric == "shot_error")].iloc[0]
    assert row.paper == 0.899 and row.difference == pytest.approx(row.ours - 0.899) and row.n_training_seeds == 2
    strict_json((out / "report.json").read_text())
    if shutil.which("pdflatex"):
        assert (out / "report.pdf").exists()
    else:
        assert "not compiled" in result["latex"]


def test_bad_inputs_give_clear_errors(tmp_path, settings):
    with pytest.raises(ReportError, match="no results"):
        find_results([str(tmp_path / "nothing")])
    rng = np.random.default_rng(2)
    fake_result(tmp_path, "x0", (1, 2), "free_kick", rng, training="A")
    fake_result(tmp_path, "x1", (1, 2), "free_kick", rng, training="B", extra_cfg={"dr": {"enabled": False}})
    with pytest.raises(ReportError, match="mixes results of different configs.*dr"):
        aggregate(place(find_results([str(tmp_path)])).rows)
    (tmp_path / "x1" / "summary.json").unlink()
    p = tmp_path / "x0" / "episodes.parquet"
    p.write_bytes(p.read_bytes()[:100])
    with pytest.raises(ReportError, match="cannot be read"):
        make_report([str(tmp_path)], tmp_path / "out", **settings)


def test_real_world_table_counts_valid_launches():
    trials = pd.DataFrame({"target_y": [3.0, 0.0, 0.0, -3.0], "contact": [True, True, False, True],
                           "alive": [True, True, True, False], "shot_error": [0.4, 0.9, 4.0, 1.5],
                           "peak_speed_post": [8.0, 6.0, 0.0, 0.5]})
    moving = trials.iloc[:2]
    t = real_world_rows(trials, moving, launch_speed=1.0, width=8.0)
    assert t.loc["Overall", "n_total"] == 4 and t.loc["Overall", "n_valid"] == 2
    assert t.loc["Overall", "success_05"] == 50.0 and t.loc["Overall", "success_10"] == 100.0
    assert t.loc["Overall", "contact"] == 75.0 and t.loc["Overall", "alive"] == 75.0
    assert t.loc["Left", "n_total"] == 1 and t.loc["Right", "n_valid"] == 0
    assert t.loc["Overall", "shot_error"] == pytest.approx(0.65) and t.loc["Overall", "shot_error_std"] == pytest.approx(0.25)
    assert np.isnan(t.loc["Right", "shot_error"])   # numbers only: no valid launch is NaN (null in JSON), never "--"
    assert r"& $0.65\pm0.25$ &" in real_world_latex(t, "test", "hardware")   # mean +- std in math mode
    assert t.loc["Moving-ball", "n_total"] == 2
    # the paper's layout: a Free-kick group with indented overall and sides, then the Moving-ball row
    tex = real_world_latex(t, "test", "hardware").splitlines()
    body = tex[tex.index(r"\midrule") + 1:tex.index(r"\bottomrule")]
    assert body[0] == r"\textit{Free-kick} \\" and body[1].startswith(r"\quad Overall & 4 & 2 & 50.0 & 100.0")
    assert body[2] == r"\addlinespace[2pt]" and body[3].startswith(r"\quad\quad Left & 1")
    assert body[-2] == r"\addlinespace[4pt]" and body[-1].startswith(r"\textit{Moving-ball} & 2")
    assert r"@{}lcccccccc@{}" in "\n".join(tex) and r"\label{tab:hardware}" in "\n".join(tex)


def test_related_work_table_has_grouped_header_daggers_and_bold_ours():
    tex = related_work_latex({"HumanX": [False, False, True, False, False], "Ours": [True] * 5}, ["HumanX"], "Ours")
    assert r" & \multicolumn{3}{c}{Shooting capability} & \multicolumn{2}{c}{Deployment}" in tex
    assert r"Method & Point-acc & Speed & Moving & Ego & Out \\" in tex
    assert r"\cmidrule(lr){2-4}\cmidrule(lr){5-6}" in tex
    assert r"HumanX$^\dagger$ & \xmark & \xmark & \cmark" in tex and r"\textbf{Ours} & \cmark" in tex


def test_json_files_never_hold_nan(tmp_path):
    from robonaldo.core import jsonio
    from robonaldo.results.metrics import summarize

    summary = summarize(episodes(np.random.default_rng(6), 8))  # no ball direction: direction_cos is NaN
    assert math.isnan(summary["direction_cos"])
    path = jsonio.write(tmp_path / "summary.json", {**summary, "rows": [float("inf"), np.float32("nan")]})
    data = strict_json(path.read_text())
    assert data["direction_cos"] is None and data["rows"] == [None, None]


def test_table1_caption_labels_and_bold_only_for_a_best_method():
    from robonaldo.results.metrics import METRICS

    cols = pd.MultiIndex.from_tuples([(s, m) for s in ("mean", "std") for m in METRICS] + [("n", "")])
    # two free-kick methods: equal on every metric except shot error (stage 2 lower = better)
    vals = {"stage1_free_kick": [0.0, 0.0, 3.0, 1.0, 0.0, 0.0], "stage2_free_kick": [0.0, 0.0, 2.0, 1.0, 0.0, 0.0]}
    agg = pd.DataFrame([v + [0.0] * 6 + [1] for v in vals.values()], index=list(vals), columns=cols)
    tex, _ = table1(agg)
    assert r"\centering\small" in tex and r"\label{tab:main}\label{tab:ablation}" in tex
    assert "Nominal policies and metrics are bold" in tex
    s2 = next(x for x in tex.splitlines() if x.startswith(r"\quad \textbf{\method{} stage~2}"))
    s1 = next(x for x in tex.splitlines() if x.startswith(r"\quad Stage~1 motion tracking"))
    assert s2.count("boldmath") == 1 and "{\\boldmath $2.000" in s2    # the best shot error only: ties mark nothing
    assert "boldmath" not in s1


def trials_csv(path: Path, rows: list[dict]) -> Path:
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


TRIAL = {"target_y": 0.0, "contact": True, "alive": True, "shot_error": 0.4, "peak_speed_post": 9.0,
         "regime": "free_kick"}


@pytest.mark.parametrize("column, value, message", [
    ("shot_error", "far", "column shot_error needs numbers; row 3 has 'far'"),
    ("contact", "maybe", "column contact needs true/false"),
    ("regime", "penalty", "unknown regime 'penalty'"),
])
def test_a_bad_trials_csv_is_one_clear_error(tmp_path, column, value, message):
    from robonaldo.results.report import read_trials_csv

    path = trials_csv(tmp_path / "t.csv", [TRIAL, {**TRIAL, column: value}])
    with pytest.raises(ReportError, match=message):
        read_trials_csv(path)
    assert read_trials_csv(trials_csv(tmp_path / "ok.csv", [TRIAL, {**TRIAL, "contact": "False"}])).contact.tolist() \
        == [True, False]


def test_tex_from_paths_is_escaped_and_compiled_without_shell_escape(tmp_path, settings):
    from robonaldo.core import tex

    assert tex.escape(r"a_b\input{x}%$#&~^") == \
        r"a\_b\textbackslash{}input\{x\}\%\$\#\&\textasciitilde{}\^{}"
    rng = np.random.default_rng(3)
    fake_result(tmp_path / "runs", "a0", (1, 2), "free_kick", rng)
    hostile = tmp_path / r"x\input{" / "etc" / r"hostname}\write18{touch pwned}_%"   # the path reads \input{/etc/...}
    hostile.mkdir(parents=True)
    trials = trials_csv(hostile / "t.csv", [TRIAL] * 3)
    out = tmp_path / "rep"
    make_report([str(tmp_path / "runs" / "**")], out, **settings, trials_csv=trials)
    doc = (out / "report.tex").read_text()
    assert r"x\textbackslash{}input\{/etc/hostname\}" in doc and r"\input{/etc" not in doc
    assert not (out / "pwned").exists()
    if shutil.which("pdflatex"):
        assert (out / "report.pdf").exists()


def test_a_failed_compile_raises_after_writing_the_tex(tmp_path, settings, monkeypatch):
    from robonaldo.core import tex

    def broken(path):
        raise tex.TexError(f"pdflatex failed on {path}: ! Undefined control sequence. (log: x.log)")

    monkeypatch.setattr(tex, "compile_pdf", broken)
    fake_result(tmp_path / "runs", "a0", (1, 2), "free_kick", np.random.default_rng(4))
    with pytest.raises(ReportError, match="Undefined control sequence"):
        make_report([str(tmp_path / "runs" / "**")], tmp_path / "rep", **settings)
    assert (tmp_path / "rep" / "report.tex").exists() and (tmp_path / "rep" / "report.json").exists()


@pytest.mark.parametrize("source, title", [("sim2sim", "Simulated shooting trials"), ("hardware", "Real-world"),
                                           (None, "does not say whether they are simulated")])
def test_trials_are_titled_by_their_source_and_simulation_never_real_world(tmp_path, settings, source, title):
    rng = np.random.default_rng(5)
    fake_result(tmp_path / "runs", "a0", (1, 2), "free_kick", rng)
    rows = [TRIAL] * 3 if source is None else [{**TRIAL, "source": source}] * 3
    out = tmp_path / "rep"
    make_report([str(tmp_path / "runs" / "**")], out, **settings, trials_csv=trials_csv(tmp_path / "t.csv", rows))
    doc = (out / "report.tex").read_text()
    assert title in doc
    if source != "hardware":
        assert "Real-world" not in doc
    make_report([str(tmp_path / "runs" / "**")], tmp_path / "rep2", **settings)   # no trials: Table-1 episodes
    doc = (tmp_path / "rep2" / "report.tex").read_text()
    assert "Simulated shooting results in the hardware table" in doc and "Real-world" not in doc


def test_one_training_seed_prints_no_spread_and_rows_below_the_papers_scale_are_marked(tmp_path):
    rng = np.random.default_rng(6)
    d = fake_result(tmp_path, "a0", (1,), "free_kick", rng)
    summary = json.loads((d / "summary.json").read_text())
    summary["training"] = {"env_steps": 3.1e7, "paper_env_steps": 9.8304e9, "device": "CPU", "deviations": {},
                           "deviations_unrecorded_pieces": []}
    (d / "summary.json").write_text(json.dumps(summary))
    fake_result(tmp_path, "b0", (1, 2), "free_kick", rng)   # no training record: scale not recorded
    agg = aggregate(place(find_results([str(tmp_path)])).rows)
    tex, _ = table1(agg)
    row = next(line for line in tex.splitlines() if line.startswith(r"\quad Stage~1"))
    assert r"\pm" not in row and row.split(" & ")[0].endswith(r"$^\dagger$")
    assert "3.1e+07 env steps on a CPU, 0.32" in tex and "training scale not recorded" in tex


def test_rows_trained_with_values_other_than_conf_say_which_or_that_it_was_not_recorded(tmp_path):
    rng = np.random.default_rng(7)
    for name, row, training in (
            ("a0", (1,), {"deviations": {"reward.motion.motion_anchor_pos.weight": {"value": 0.5, "default": 0.1}},
                          "deviations_unrecorded_pieces": []}),
            ("b0", (1, 2), {"deviations": {}, "deviations_unrecorded_pieces": [1]}),    # a piece of an older trainer
            ("c0", (1, 2, 3), {"deviations": {}, "deviations_unrecorded_pieces": []})):  # the paper's values
        d = fake_result(tmp_path, name, row, "free_kick", rng)
        summary = json.loads((d / "summary.json").read_text())
        summary["training"] = {"env_steps": 1e10, "paper_env_steps": 9.8304e9, "device": "GPU", **training}
        (d / "summary.json").write_text(json.dumps(summary))
    agg = aggregate(place(find_results([str(tmp_path)])).rows)
    tex, _ = table1(agg)
    marked = [line.split(" & ")[0] for line in tex.splitlines() if line.startswith(r"\quad ") and "ddagger" in line]
    assert len(marked) == 2, marked
    caption = tex[tex.index("ddagger"):]
    assert r"reward.motion.motion\_anchor\_pos.weight=0.5 (conf: 0.1)" in caption
    assert "was not recorded" in caption
    other = comparison(agg).groupby("row").other_than_conf.first()
    assert other["stage1_free_kick"] == "reward.motion.motion_anchor_pos.weight=0.5 (conf: 0.1)"
    assert other["stage3_free_kick"] == ""


def test_a_row_names_what_its_earlier_stages_were_trained_with_other_than_conf(tmp_path):
    """A Stage 2 row whose own stage has the paper's values but whose Stage 1 parent did not (eval's
    ``training.earlier_stages``) is marked, and its footnote names the Stage-1 value."""
    d = fake_result(tmp_path, "s2", (1, 2), "free_kick", np.random.default_rng(7))
    summary = json.loads((d / "summary.json").read_text())
    summary["training"] = {"env_steps": 1e10, "paper_env_steps": 9.8304e9, "device": "GPU", "deviations": {},
                           "deviations_unrecorded_pieces": [],
                           "earlier_stages": ["stage 1: motion.sampling=uniform (conf: adaptive)"]}
    (d / "summary.json").write_text(json.dumps(summary))
    tex, _ = table1(aggregate(place(find_results([str(tmp_path)])).rows))
    marked = [line.split(" & ")[0] for line in tex.splitlines() if line.startswith(r"\quad ") and "ddagger" in line]
    assert len(marked) == 1, marked
    assert "stage 1: motion.sampling=uniform (conf: adaptive)" in tex[tex.index("ddagger"):]


def test_appendix_stages_come_from_the_full_methods_runs_never_a_baselines(tmp_path):
    import dataclasses

    from robonaldo.lineage import runs
    from robonaldo.cli.compose import compose_config
    from robonaldo.results.report_tables import AppendixError, appendix_tables, stage_configs
    from robonaldo.learn.train import asdict_safe

    defaults = {s: compose_config([f"stage={s}"]) for s in (1, 2, 3)}

    def checkpoint(name: str, method: str, w_motion: float) -> Path:
        cfg = defaults[2]
        cfg = dataclasses.replace(cfg, stage=dataclasses.replace(cfg.stage, w_motion=w_motion))
        lineage = {"run": name, "stage": 2, "method": method, "ablation": "none",
                   "chain": [{"stage": 2, "method": method, "ablation": "none", "seed": 0, "run": name}]}
        path = tmp_path / name / "model_9.pt"
        path.parent.mkdir()
        runs.save_checkpoint({"infos": {"config": asdict_safe(cfg), "lineage": lineage}}, path)
        return path

    ppo, ours = checkpoint("ppo_run", "ppo", 0.0), checkpoint("our_run", "robonaldo", 0.75)
    configs = stage_configs([ppo, ours], defaults)
    assert configs[2][0].stage.w_motion == 0.75 and configs[2][1] == "run our_run (method robonaldo, ablation none)"
    assert configs[1][1].startswith("packaged default")
    tables = appendix_tables(configs)
    assert "our\\_run (method robonaldo" in tables and "ppo\\_run" not in tables
    (ours.parent / "model_9.pt").unlink()
    runs.save_checkpoint({"infos": {"config": {"stage": {"id": 2, "w_motion": "lots"}},
                                    "lineage": {"run": "bad", "chain": [{"method": "robonaldo", "ablation": "none"}]}}},
                         ours)
    with pytest.raises(AppendixError, match="does not fit this version's schema"):
        stage_configs([ours], defaults)


def test_appendix_finds_a_parent_trained_on_another_machine_among_the_shipped_models(tmp_path):
    import dataclasses
    import json

    from robonaldo.lineage import runs
    from robonaldo.cli.compose import compose_config
    from robonaldo.results.report_tables import AppendixError, stage_configs
    from robonaldo.learn.train import asdict_safe

    defaults = {s: compose_config([f"stage={s}"]) for s in (1, 2)}
    s1 = dataclasses.replace(defaults[1], stage=dataclasses.replace(defaults[1].stage, w_reg=0.2))
    models = tmp_path / "models"
    shipped = models / "stage1" / "model_9.pt"
    shipped.parent.mkdir(parents=True)
    chain1 = [{"stage": 1, "method": "robonaldo", "ablation": "none", "seed": 0, "run": "s1run"}]
    runs.save_checkpoint({"infos": {"config": asdict_safe(s1), "lineage": {"run": "s1run", "chain": chain1}}}, shipped)
    (models / "stage1" / "model.json").write_text(json.dumps(
        {"name": "stage1", "checkpoint": "model_9.pt", "iteration": 9, "lineage": {"run": "s1run"}}))
    child = tmp_path / "s2run" / "model_4.pt"
    child.parent.mkdir()
    lineage = {"run": "s2run", "chain": chain1 + [{"stage": 2, "method": "robonaldo", "ablation": "none", "seed": 0,
                                                   "run": "s2run"}],
               "parent": {"run": "s1run", "iteration": 9, "checkpoint": "/elsewhere/s1run/model_9.pt"}}
    runs.save_checkpoint({"infos": {"config": asdict_safe(defaults[2]), "lineage": lineage}}, child)

    assert stage_configs([child], defaults)[1][1].startswith("packaged default")   # the recorded file is gone
    found = stage_configs([child], defaults, models)
    assert found[1][0].stage.w_reg == 0.2 and found[1][1].startswith("run s1run")
    (models / "stage1" / "model.json").write_text("{damaged")
    with pytest.raises(AppendixError, match="model.json cannot be read"):
        stage_configs([child], defaults, models)


def test_figure_captions_name_the_row_in_words():
    from robonaldo.results.report import figure_caption

    assert figure_caption("heatmaps_stage2_free_kick", []) == "Target-conditioned heatmaps: RoboNaldo stage 2 (free-kick)."
    assert "Stage 2 zero-shot (moving)" in figure_caption("heatmaps_paper", ["stage2_zero_shot_moving"])
    assert figure_caption("heatmaps_unmatched_S1_moving", []).endswith(r"fit no Table 1 row: S1\_moving.")


def test_rows_trained_on_another_motion_than_the_papers_say_which(tmp_path):
    rng = np.random.default_rng(8)
    for name, row, motion in (("a0", (1,), "synth_kick"), ("b0", (1, 2), "right_kick"), ("c0", (1, 2, 3), None)):
        d = fake_result(tmp_path, name, row, "free_kick", rng)
        summary = json.loads((d / "summary.json").read_text())
        if motion:
            summary["lineage"]["motion"] = motion
        (d / "summary.json").write_text(json.dumps(summary))
    agg = aggregate(place(find_results([str(tmp_path)])).rows)
    tex, _ = table1(agg, paper_motion="right_kick")
    marked = [line.split(" & ")[0] for line in tex.splitlines() if line.startswith(r"\quad ") and r"$^\S$" in line]
    assert len(marked) == 1 and marked[0].startswith(r"\quad Stage~1"), marked
    assert r"$^\S$ Trained on a reference motion other than the paper's (right\_kick): synth\_kick (" in tex
    assert r"$^\S$" not in table1(agg)[0]   # no paper motion given: nothing to compare with
    moved = comparison(agg, "right_kick").groupby("row").motion_other_than_paper.first()
    assert moved["stage1_free_kick"] == "synth_kick" and moved["stage2_free_kick"] == ""
