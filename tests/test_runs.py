"""robonaldo.lineage.runs on hand-made run records: picking by recorded time (never file times), the candidates a
stage starts from (none, one, several), resume continuing a training, run ids and checkpoint references."""

import dataclasses
import json
import os
from pathlib import Path

import pytest

from robonaldo.lineage import runs


def make_run(root: Path, rid: str, created: str, stage=1, seed=0, parent=None, resumed_from=None, chain=None,
             iterations=(1,), ablation="none") -> dict:
    """A run dir with run.json and tiny checkpoints whose infos carry the same lineage."""
    d = root / rid
    d.mkdir(parents=True)
    step = {"stage": stage, "method": "robonaldo", "ablation": ablation, "seed": seed, "run": rid}
    rec = {"run": rid, "created": created, "stage": stage, "seed": seed, "method": "robonaldo", "ablation": ablation,
           "motion": "synth_kick", "experiment": {"train": "robonaldo", "row": "none"}, "parent": parent,
           "resumed_from": resumed_from, "chain": chain or [step]}
    (d / "run.json").write_text(json.dumps(rec))
    for it in iterations:
        runs.save_checkpoint({"infos": {"lineage": rec}}, d / f"model_{it}.pt")
    return rec


@pytest.fixture
def cfg2():
    """Stage 2 of seed 0 (the composed config, stage replaced)."""
    from robonaldo.cli.compose import compose_config

    return compose_config(["stage=2"])


def with_(cfg, **top):
    return dataclasses.replace(cfg, **top)


def test_run_id_is_the_dir_relative_to_the_root(tmp_path):
    assert runs.run_id(tmp_path / "a" / "b" / "0", tmp_path) == "a/b/0"
    assert runs.run_id(Path("/elsewhere/x"), tmp_path) == "/elsewhere/x"


def test_parent_none_one_several(tmp_path, cfg2):
    with pytest.raises(runs.LineageError, match="train it first"):
        runs.resolve_parent(cfg2, tmp_path)
    make_run(tmp_path, "d/early", "2026-01-01T00:00:00+00:00", iterations=(0, 4, 10))
    make_run(tmp_path, "d/other_seed", "2026-01-03T00:00:00+00:00", seed=1)
    make_run(tmp_path, "d/ablated", "2026-01-03T00:00:00+00:00", ablation="x")
    make_run(tmp_path, "d/stage2", "2026-01-03T00:00:00+00:00", stage=2)
    parent = runs.resolve_parent(cfg2, tmp_path)
    assert parent["run"] == "d/early" and parent["iteration"] == 10  # its newest checkpoint, by iteration
    assert parent["lineage"]["run"] == "d/early"
    make_run(tmp_path, "d/late", "2026-01-02T00:00:00+00:00")
    with pytest.raises(runs.LineageError, match="2 fit") as e:
        runs.resolve_parent(cfg2, tmp_path)
    assert "d/early" in str(e.value) and "d/late" in str(e.value) and "11 iterations" in str(e.value)
    assert runs.resolve_parent(with_(cfg2, init_from="d/late"), tmp_path)["run"] == "d/late"
    ckpt = tmp_path / "d" / "early" / "model_4.pt"
    assert runs.resolve_parent(with_(cfg2, init_from=str(ckpt)), tmp_path)["iteration"] == 4


def test_a_resumed_run_continues_its_training_and_is_one_candidate(tmp_path, cfg2):
    first = make_run(tmp_path, "d/a", "2026-01-01T00:00:00+00:00", iterations=(3,))
    ref = {"run": "d/a", "checkpoint": "x", "iteration": 3}
    make_run(tmp_path, "d/b", "2026-01-02T00:00:00+00:00", resumed_from=ref, chain=first["chain"], iterations=(9,))
    parent = runs.resolve_parent(cfg2, tmp_path)
    assert parent["run"] == "d/b" and parent["iteration"] == 9


def test_picking_follows_the_recorded_time_not_the_file_times(tmp_path, cfg):
    make_run(tmp_path, "d/recorded_newer", "2026-01-02T00:00:00+00:00", iterations=(2,))
    make_run(tmp_path, "d/recorded_older", "2026-01-01T00:00:00+00:00", iterations=(50,))
    old = (tmp_path / "d" / "recorded_newer" / "model_2.pt")
    os.utime(old, (1_000_000, 1_000_000))  # the file looks ancient
    ref, others = runs.resolve_resume(with_(cfg, resume=True), tmp_path)
    assert ref["run"] == "d/recorded_newer" and [r.id for r in others] == ["d/recorded_older"]


def test_run_rows_and_unrecorded_dirs(tmp_path):
    make_run(tmp_path, "d/a", "2026-01-01T00:00:00+00:00", iterations=(0, 7))
    (tmp_path / "d" / "legacy").mkdir()
    (tmp_path / "d" / "legacy" / "run.json").write_text(json.dumps({"stage": 1, "seed": 0}))  # older format
    rows = runs.run_rows(tmp_path)
    assert [(r["id"], r["iterations"], Path(r["checkpoint"]).name) for r in rows] == [("d/a", 8, "model_7.pt")]
    with pytest.raises(runs.LineageError, match="neither a checkpoint file nor the id"):
        runs.resolve_reference("d/legacy", tmp_path)


def test_a_key_that_pieces_set_to_different_values_names_each_with_its_pieces():
    """The lineage of models:stage1: piece 2 sets the drift threshold to 0.5, piece 3 none, piece 4 to 0.8, and
    piece 1 recorded nothing; the first value alone would hide piece 4's."""
    drift = "termination.anchor_drift"
    progress = {"pieces": [{}, {"deviations": {drift: {"value": 0.5, "default": None}, "a": {"value": 1, "default": 2}}},
                           {"deviations": {"a": {"value": 1, "default": 2}}},
                           {"deviations": {drift: {"value": 0.8, "default": None}}}]}
    merged, unrecorded = runs.training_deviations(progress)
    assert unrecorded == [1]
    assert merged["a"] == {"value": 1, "default": 2, "pieces": [2, 3], "values": [{"value": 1, "pieces": [2, 3]}]}
    assert merged[drift]["pieces"] == [2, 4]
    assert merged[drift]["values"] == [{"value": 0.5, "pieces": [2]}, {"value": 0.8, "pieces": [4]}]
    assert runs.deviation_text(drift, merged[drift]) == f"{drift}=0.5 (piece 2); 0.8 (piece 4) (conf: null)"
    assert runs.deviation_text("a", merged["a"]) == "a=1 (pieces 2-3) (conf: 2)"   # piece 4 did not set it
    everywhere = {"pieces": [{}, *({"deviations": {"a": {"value": 1, "default": 2}}} for _ in range(3))]}
    assert runs.deviation_text("a", runs.training_deviations(everywhere)[0]["a"]) == "a=1 (conf: 2)"
    assert runs.piece_numbers([10, 11, 12, 14, 16, 17]) == "pieces 10-12, 14, 16-17"
