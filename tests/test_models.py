"""Training in pieces and shipped models: a resumed training carries its totals (iterations, env steps, hours,
each piece's machine) in progress.jsonl and its checkpoints; ``robonaldo models ship`` copies a checkpoint into
``models/<name>/`` with its curve over all pieces; ``checkpoint=models:<name>`` resolves it; a resume of another
stage and a run outside the runs root are refused."""

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from robonaldo.core import jsonio
from robonaldo.lineage import models, runs
from robonaldo.cli.commands import app
from test_train import TINY, in_tmp  # noqa: F401 - the fixture

cli = CliRunner()


def train(*args):
    r = cli.invoke(app, ["train", *TINY, *args])
    assert r.exit_code == 0, r.output
    return r


@pytest.fixture
def two_pieces(in_tmp):  # noqa: F811
    """Stage 1 trained 2 iterations, then continued to 4 from its checkpoint file (as from models/ on another
    machine): the second piece's run dir and checkpoint."""
    train("stage=1", "hydra.run.dir=outputs/train/piece1")
    first = in_tmp / "piece1" / "model_1.pt"
    r = train("stage=1", "resume=true", f"checkpoint={first}", "train.max_iterations=4",
              "hydra.run.dir=outputs/train/piece2")
    return in_tmp / "piece2", r.output


def test_a_resumed_training_logs_and_saves_the_totals_of_all_its_pieces(two_pieces):
    run_dir, output = two_pieces
    rows = jsonio.read_lines(run_dir / "progress.jsonl")
    assert [r["iteration"] for r in rows] == [2, 3]
    steps = 4 * 4   # TINY: 4 worlds x 4 steps
    assert [r["piece"] for r in rows] == [2, 2]
    assert [r["cumulative_env_steps"] for r in rows] == [3 * steps, 4 * steps]
    assert rows[1]["cumulative_hours"] > rows[0]["cumulative_hours"] > 0
    progress = runs.load_infos(run_dir / "model_3.pt")["progress"]
    assert progress["iterations"] == 4 and progress["env_steps"] == 4 * steps
    assert [p["iterations"] for p in progress["pieces"]] == [2, 2]
    assert [p["first_iteration"] for p in progress["pieces"]] == [0, 2]
    assert all(p["machine"] and "cores" in p["machine"] and p["device"] == "CPU" for p in progress["pieces"])
    assert progress["hours"] == pytest.approx(sum(p["hours"] for p in progress["pieces"]))
    assert f"training total over 2 pieces: 4 iterations, {4 * steps} env steps" in output


def test_a_piece_on_a_gpu_names_it_and_a_training_over_both_says_so(monkeypatch):
    import torch

    monkeypatch.setattr(torch.cuda, "get_device_name", lambda device=None: "NVIDIA H100 80GB HBM3")
    assert runs.machine("cuda:0", 4) == f"{runs.cpu_model()}; 4 x NVIDIA H100 80GB HBM3"
    assert runs.machine("cpu") == runs.cpu_model() and "cores" in runs.cpu_model()
    assert runs.pieces_device({"pieces": [{"device": "CPU"}, {}]}, "cuda:0") == "CPU and GPU"   # {}: not recorded
    assert runs.pieces_device({"pieces": [{}, {}]}, "cpu") == "CPU"
    assert runs.pieces_device({"pieces": []}, None) is None


def test_ship_keeps_one_checkpoint_the_whole_curve_and_resolves_by_name(two_pieces, tmp_path, cfg):
    run_dir, _ = two_pieces
    root = tmp_path / "models"
    shipped = models.ship(run_dir.parent / "piece1" / "model_1.pt", "stage1", root, models.paper_env_steps(cfg))
    shipped = models.ship(run_dir / "model_3.pt", "stage1", root, models.paper_env_steps(cfg))
    assert sorted(p.name for p in shipped.parent.iterdir()) == [
        "curve.png", "model.json", "model_3.pt", "model_3.pt.sha256", "progress.csv"]   # the older one is gone
    assert jsonio.hash_problem(shipped) is None
    curve = models._read_curve(shipped.parent / "progress.csv")
    assert [r["iteration"] for r in curve] == [0, 1, 2, 3] and [r["piece"] for r in curve] == [1, 1, 2, 2]
    manifest = json.loads((shipped.parent / "model.json").read_text())
    assert manifest["progress"]["env_steps"] == 64 and manifest["stage"] == 1
    assert manifest["paper_scale"]["fraction"] == pytest.approx(64 / (100000 * 4096 * 24))
    readme = (root / "README.md").read_text()
    assert re.search(r"\| models:stage1 \| 1 \| robonaldo \| synth_kick \| 4 \| 4 \| 64 \|", readme), readme
    ref = runs.resolve_reference("models:stage1", run_dir.parent, root)
    assert Path(ref["checkpoint"]) == shipped.resolve() and ref["iteration"] == 3
    with pytest.raises(runs.LineageError, match="shipped: stage1"):
        runs.resolve_reference("models:stage9", run_dir.parent, root)
    with pytest.raises(models.ShipError, match="plain folder name"):
        models.ship(shipped, "../x", root, 1)


def shipped_then_resumed(in_tmp, root: Path, cfg) -> None:  # noqa: F811
    """Piece 1 shipped as models:stage1 under ``root``, then piece 2 resumed from it (to 3 iterations)."""
    train("stage=1", "hydra.run.dir=outputs/train/piece1")
    models.ship(in_tmp / "piece1" / "model_1.pt", "stage1", root, models.paper_env_steps(cfg))
    train("stage=1", "resume=true", "checkpoint=models:stage1", f"train.models_root={root}",
          "train.max_iterations=3", "hydra.run.dir=outputs/train/piece2")


def test_the_next_piece_resumes_a_shipped_model_and_ship_extends_its_curve(in_tmp, tmp_path, cfg):  # noqa: F811
    root = tmp_path / "models"
    shipped_then_resumed(in_tmp, root, cfg)
    shipped = models.ship(in_tmp / "piece2" / "model_2.pt", "stage1", root, models.paper_env_steps(cfg))
    curve = models._read_curve(shipped.parent / "progress.csv")
    assert [r["iteration"] for r in curve] == [0, 1, 2] and [r["piece"] for r in curve] == [1, 1, 2]
    progress = runs.load_infos(shipped)["progress"]
    assert progress["iterations"] == 3 and len(progress["pieces"]) == 2


def test_ship_refuses_an_eval_of_another_checkpoint(two_pieces, tmp_path, cfg):
    run_dir, _ = two_pieces
    ev = tmp_path / "ev"
    ev.mkdir()
    summary = {"checkpoint": str(run_dir.parent / "piece1" / "model_1.pt"), "regime": "free_kick",
               **{k: 0.0 for k in models.EVAL_KEYS}}
    (ev / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(models.ShipError, match="evaluated another checkpoint"):
        models.ship(run_dir / "model_3.pt", "stage1", tmp_path / "models", 1, (ev,))
    summary["checkpoint"] = str(run_dir / "model_3.pt")
    (ev / "summary.json").write_text(json.dumps(summary))
    shipped = models.ship(run_dir / "model_3.pt", "stage1", tmp_path / "models", 1, (ev,))
    assert json.loads((shipped.parent / "model.json").read_text())["evals"][0]["regime"] == "free_kick"
    assert "(not conf's)" not in (tmp_path / "models" / "README.md").read_text()
    # an eval that ended episodes by a term other than conf's says so in the table
    summary["terminations"] = {"from": "checkpoint", "terms": ["anchor_drift"], "other_than_conf": ["anchor_drift"]}
    (ev / "summary.json").write_text(json.dumps(summary))
    shipped = models.ship(run_dir / "model_3.pt", "stage1", tmp_path / "models", 1, (ev,))
    assert json.loads((shipped.parent / "model.json").read_text())["evals"][0]["terminations"] == summary["terminations"]
    assert "| free_kick, 0.0 ep., ended also by anchor_drift (not conf's) |" in (tmp_path / "models" / "README.md").read_text()
    assert (tmp_path / "models" / "README.md").read_text().splitlines()[-1].endswith("| 0.00 m/s | -- |")
    summary["action_rate"] = 12.34   # an eval that recorded how jerky the policy is
    (ev / "summary.json").write_text(json.dumps(summary))
    shipped = models.ship(run_dir / "model_3.pt", "stage1", tmp_path / "models", 1, (ev,))
    assert json.loads((shipped.parent / "model.json").read_text())["evals"][0]["action_rate"] == 12.34
    assert (tmp_path / "models" / "README.md").read_text().splitlines()[-1].endswith("| 0.00 m/s | 12.3 |")


def fake_eval(where: Path, checkpoint: Path, alive: float) -> Path:
    where.mkdir()
    summary = {"checkpoint": str(checkpoint), "regime": "free_kick", **{k: 0.0 for k in models.EVAL_KEYS},
               "episodes": 8, "alive": alive}
    (where / "summary.json").write_text(json.dumps(summary))
    return where


def test_a_later_piece_keeps_the_evals_of_the_checkpoints_it_replaced(two_pieces, tmp_path, cfg):
    run_dir, _ = two_pieces
    root, paper = tmp_path / "models", models.paper_env_steps(cfg)
    first = run_dir.parent / "piece1" / "model_1.pt"
    models.ship(first, "stage1", root, paper, (fake_eval(tmp_path / "e1", first, 25.0),))
    assert json.loads((root / "stage1" / "model.json").read_text())["eval_history"] == []
    last = run_dir / "model_3.pt"
    for i in range(2):   # shipped again (say, with another eval): the history is not repeated
        models.ship(last, "stage1", root, paper, (fake_eval(tmp_path / f"e{i + 2}", last, 50.0),))
    history = json.loads((root / "stage1" / "model.json").read_text())["eval_history"]
    assert [(h["checkpoint"], h["iterations"], h["pieces"], h["alive"]) for h in history] == [("model_1.pt", 2, 1, 25.0)]
    readme = (root / "README.md").read_text().split("## Evaluations over the pieces")[1]
    assert re.findall(r"\| models:stage1 \| (\d) \| (\d) \| .*? \| ([\d.]+) %", readme) == [
        ("1", "2", "25.0"), ("2", "4", "50.0")], readme
    train("stage=1", "hydra.run.dir=outputs/train/other")   # another training under the same name
    models.ship(run_dir.parent / "other" / "model_1.pt", "stage1", root, paper)
    assert json.loads((root / "stage1" / "model.json").read_text())["eval_history"] == []


def test_resume_refuses_a_checkpoint_of_another_stage(two_pieces):
    run_dir, _ = two_pieces
    r = cli.invoke(app, ["train", *TINY, "stage=2", "resume=true", f"checkpoint={run_dir / 'model_3.pt'}"])
    assert r.exit_code == 1 and "cannot be resumed by this run" in r.output and "stage 1 (this run: 2)" in r.output
    assert "init_from=" in r.output and "Traceback" not in r.output


def test_a_run_id_outside_the_runs_root_is_refused(two_pieces):
    run_dir, _ = two_pieces
    other = run_dir.parent.parent / "other"   # outputs/other: ../train/piece2 climbs out of it
    other.mkdir()
    with pytest.raises(runs.LineageError, match="outside the runs root"):
        runs.resolve_reference(f"../{run_dir.parent.name}/{run_dir.name}", other)
    assert runs.resolve_reference(run_dir.name, run_dir.parent)["iteration"] == 3


def test_the_shipped_models_resolve_by_name_and_are_intact():
    root = Path(__file__).resolve().parents[1] / "models"
    shipped = [m["name"] for m in models.manifests(root)]
    if not shipped:
        pytest.skip("no model shipped in models/")
    for name in shipped:
        ref = runs.resolve_reference(f"models:{name}", Path("outputs/train"), root)
        ckpt = Path(ref["checkpoint"])
        assert jsonio.hash_problem(ckpt) is None, ckpt
        manifest = json.loads((ckpt.parent / "model.json").read_text())
        assert manifest["checkpoint"] == ckpt.name and manifest["sha256"] == jsonio.sha256_of(ckpt)
        progress = runs.load_infos(ckpt)["progress"]
        assert progress == manifest["progress"] and progress["iterations"] == ref["iteration"] + 1
        assert all(p["machine"] for p in progress["pieces"])
        assert f"| models:{name} |" in (root / "README.md").read_text()


def test_ship_walks_back_through_every_unshipped_piece_to_the_shipped_model(in_tmp, tmp_path, cfg):  # noqa: F811
    """models:stage1 (piece 1) -> piece 2 -> piece 3 resumed from piece 2's run: the curve holds all three."""
    root = tmp_path / "models"
    shipped_then_resumed(in_tmp, root, cfg)
    train("stage=1", "resume=true", f"checkpoint={in_tmp / 'piece2' / 'model_2.pt'}", "train.max_iterations=5",
          "hydra.run.dir=outputs/train/piece3")
    shipped = models.ship(in_tmp / "piece3" / "model_4.pt", "stage1", root, models.paper_env_steps(cfg))
    curve = models._read_curve(shipped.parent / "progress.csv")
    assert [r["iteration"] for r in curve] == [0, 1, 2, 3, 4] and [r["piece"] for r in curve] == [1, 1, 2, 3, 3]
    assert len(runs.load_infos(shipped)["progress"]["pieces"]) == 3


PAPER_KEY = "reward.motion.motion_anchor_pos.weight"
TINY_KEYS = {"method.ppo.num_steps_per_env", "method.ppo.actor_hidden_dims", "method.ppo.critic_hidden_dims"}


def test_each_piece_records_what_it_sets_other_than_conf_and_ship_lists_it(in_tmp, tmp_path, cfg):  # noqa: F811
    """TINY's PPO values are the paper's otherwise (worlds, threads, iterations are compute and not counted); a
    second piece with the anchor weight changed records that too, and ship's table names it with its piece."""
    train("stage=1", "hydra.run.dir=outputs/train/piece1")
    r = train("stage=1", "resume=true", f"checkpoint={in_tmp / 'piece1' / 'model_1.pt'}", "train.max_iterations=3",
              f"{PAPER_KEY}=0.5", "hydra.run.dir=outputs/train/piece2")
    assert f"{PAPER_KEY}=0.5 (conf: 0.1)" in r.output
    pieces = runs.load_infos(in_tmp / "piece2" / "model_2.pt")["progress"]["pieces"]
    assert set(pieces[0]["deviations"]) == TINY_KEYS
    assert set(pieces[1]["deviations"]) == TINY_KEYS | {PAPER_KEY}
    assert pieces[1]["deviations"]["method.ppo.num_steps_per_env"] == {"value": 4, "default": 24}
    shipped = models.ship(in_tmp / "piece2" / "model_2.pt", "stage1", tmp_path / "models", 1)
    found = json.loads((shipped.parent / "model.json").read_text())["deviations"]
    assert found["from_conf"][PAPER_KEY] == {"value": 0.5, "default": 0.1, "pieces": [2],
                                             "values": [{"value": 0.5, "pieces": [2]}]}
    assert found["unrecorded_pieces"] == []
    assert f"{PAPER_KEY}=0.5 (piece 2) (conf: 0.1)" in (tmp_path / "models" / "README.md").read_text()


def test_ship_fills_the_pieces_an_older_trainer_did_not_record_from_their_configs(two_pieces, tmp_path):
    from robonaldo.cli.compose import paper_deviations

    run_dir, _ = two_pieces
    for ckpt in (run_dir.parent / "piece1" / "model_1.pt", run_dir / "model_3.pt"):   # as an older trainer saved them
        data = runs.load_checkpoint(ckpt)
        for piece in data["infos"]["progress"]["pieces"]:
            del piece["deviations"]
        runs.save_checkpoint(data, ckpt)
    shipped = models.ship(run_dir / "model_3.pt", "a", tmp_path / "models", 1)
    assert json.loads((shipped.parent / "model.json").read_text())["deviations"]["unrecorded_pieces"] == [1, 2]
    shipped = models.ship(run_dir / "model_3.pt", "b", tmp_path / "models", 1, deviations_of=paper_deviations)
    pieces = runs.load_infos(shipped)["progress"]["pieces"]
    assert [set(p["deviations"]) for p in pieces] == [TINY_KEYS, TINY_KEYS]   # piece 1's from its run beside
    assert {p["deviations_recorded_by"] for p in pieces} == {"robonaldo models ship"}
    (run_dir.parent / "piece1" / "model_1.pt").unlink()
    (run_dir.parent / "piece1" / "model_0.pt").unlink()
    shipped = models.ship(run_dir / "model_3.pt", "c", tmp_path / "models", 1, deviations_of=paper_deviations)
    manifest = json.loads((shipped.parent / "model.json").read_text())
    assert manifest["deviations"]["unrecorded_pieces"] == [1]   # its run is gone: not guessed
    assert "(conf: 24); piece 1 not recorded" in (tmp_path / "models" / "README.md").read_text()


def test_average_is_the_mean_of_the_members_and_ship_and_resume_record_it(two_pieces, tmp_path, cfg):
    """``robonaldo models average``: the mean of the floating tensors of the run's last checkpoints, the rest the
    newest's; beside the run's checkpoints, not among them; shipped with its curve and recorded as trained
    otherwise than conf/; a later piece resumes from it and keeps that record."""
    import torch

    from robonaldo.lineage import averaging

    run_dir, _ = two_pieces
    r = cli.invoke(app, ["models", "average", str(run_dir / "model_3.pt"), "--last", "2"])
    assert r.exit_code == 0, r.output
    out = run_dir / "averaged-2-3" / "model_3.pt"
    assert str(out) in r.output and jsonio.hash_problem(out) is None
    a, b, avg = (runs.load_checkpoint(p) for p in (run_dir / "model_2.pt", run_dir / "model_3.pt", out))
    for sd in ("actor_state_dict", "critic_state_dict"):
        for k, v in avg[sd].items():
            if torch.is_floating_point(v):
                assert torch.allclose(v, (a[sd][k] + b[sd][k]) / 2), (sd, k)
            else:
                assert torch.equal(v, b[sd][k]), (sd, k)   # the normalisers' counts: the newest's
    assert any(not torch.equal(a["actor_state_dict"][k], b["actor_state_dict"][k]) for k in a["actor_state_dict"])
    assert avg["iter"] == b["iter"] and avg["optimizer_state_dict"].keys() == b["optimizer_state_dict"].keys()
    members = avg["infos"]["averaged"]["checkpoints"]
    assert [(m["iteration"], m["sha256"]) for m in members] == [
        (2, jsonio.sha256_of(run_dir / "model_2.pt")), (3, jsonio.sha256_of(run_dir / "model_3.pt"))]
    assert runs.resolve_reference(str(run_dir), run_dir.parent)["checkpoint"] == str(run_dir / "model_3.pt")

    shipped = models.ship(out, "stage1", tmp_path / "models", models.paper_env_steps(cfg))
    curve = models._read_curve(shipped.parent / "progress.csv")
    assert [r["iteration"] for r in curve] == [0, 1, 2, 3]   # this piece's rows from the run dir above the average
    assert json.loads((shipped.parent / "model.json").read_text())["averaged"]["checkpoints"] == members
    said = "weights=the mean of 2 checkpoints, iterations 2-3 (piece 2) (conf: one checkpoint)"
    assert said in (tmp_path / "models" / "README.md").read_text()

    train("stage=1", "resume=true", f"checkpoint={out}", "train.max_iterations=5", "hydra.run.dir=outputs/train/p3b")
    again = models.ship(run_dir.parent / "p3b" / "model_4.pt", "b", tmp_path / "models", models.paper_env_steps(cfg))
    curve = models._read_curve(again.parent / "progress.csv")   # through the average's run, not a gap
    assert [r["iteration"] for r in curve] == [0, 1, 2, 3, 4] and [r["piece"] for r in curve] == [1, 1, 2, 2, 3]
    train("stage=1", "resume=true", f"checkpoint={shipped}", "train.max_iterations=5", "hydra.run.dir=outputs/train/p3")
    pieces = runs.load_infos(run_dir.parent / "p3" / "model_4.pt")["progress"]["pieces"]
    assert averaging.WEIGHTS_KEY in pieces[1]["deviations"] and averaging.WEIGHTS_KEY not in pieces[2]["deviations"]
    found, _ = runs.training_deviations({"pieces": pieces})
    assert found[averaging.WEIGHTS_KEY]["pieces"] == [2]


def test_average_refuses_too_few_checkpoints_and_those_of_two_configs(two_pieces):
    from robonaldo.lineage import averaging

    run_dir, _ = two_pieces
    for args, said in ((["--last", "3"], "has 2 checkpoints on its save interval (1)"),
                       (["--last", "1"], "at least 2 checkpoints")):
        r = cli.invoke(app, ["models", "average", str(run_dir / "model_3.pt"), *args])
        assert r.exit_code == 1 and said in r.output and "Traceback" not in r.output, r.output
    other = runs.load_checkpoint(run_dir / "model_2.pt")
    other["infos"]["config"]["reward"] = {"changed": True}
    runs.save_checkpoint(other, run_dir / "model_2.pt")
    with pytest.raises(averaging.AverageError, match="model_2.pt was trained with another config"):
        averaging.average(averaging.members(run_dir, 2))


def test_a_later_stage_names_what_its_earlier_stages_set_other_than_conf(in_tmp, tmp_path):  # noqa: F811
    """Stage 1 trained with the anchor weight changed, shipped; Stage 2 from it: its rows name the Stage-1 value,
    found through the parent's recorded file, else through the shipped model of the same run and iteration, and an
    ancestor found nowhere is said so."""
    root = tmp_path / "models"
    train("stage=1", f"{PAPER_KEY}=0.5", "hydra.run.dir=outputs/train/s1")
    models.ship(in_tmp / "s1" / "model_1.pt", "stage1", root, 1)
    train("stage=2", f"init_from={in_tmp / 's1' / 'model_1.pt'}", "hydra.run.dir=outputs/train/s2")
    lineage = runs.checkpoint_lineage(in_tmp / "s2" / "model_1.pt")
    said = f"stage 1: {PAPER_KEY}=0.5 (conf: 0.1)"
    assert said in models.ancestor_deviations(lineage, root)
    (in_tmp / "s1" / "model_1.pt").unlink()   # the recorded path is gone, as on another machine
    assert said in models.ancestor_deviations(lineage, root)
    gone = models.ancestor_deviations(lineage, tmp_path / "elsewhere")
    assert gone == ["the parent s1 at iteration 1: not found, its values unknown"]
    models.ship(in_tmp / "s2" / "model_1.pt", "stage2", root, 1)
    row = next(r for r in (root / "README.md").read_text().splitlines() if r.startswith("| models:stage2 |"))
    assert "earlier stages: stage 1: " in row and f"{PAPER_KEY}=0.5 (conf: 0.1)" in row
    (root / "stage1" / "model_1.pt").write_bytes(b"not a checkpoint")
    assert models.ancestor_deviations(lineage, root) == [
        f"the parent s1 at iteration 1: {root / 'stage1' / 'model_1.pt'} unreadable or of an older trainer, "
        "its values unknown"]
