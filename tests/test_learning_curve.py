"""The scripts of benchmarks/: learning_curve.py finds its run without parsing the trainer's output (any checkout name);
cold_after_physics.py times its situations."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "learning_curve.py"


@pytest.mark.slow
def test_learning_curve_script_end_to_end(tmp_path):
    out = tmp_path / "curve"
    r = subprocess.run([sys.executable, str(SCRIPT), "--minutes", "2", "--num-envs", "4", "--out", str(out),
                        "--runs-root", str(tmp_path / "outputs" / "train"), "method.ppo.num_steps_per_env=4",
                        "train.max_iterations=2", "sim.nthread=2", "method.ppo.actor_hidden_dims=[32]",
                        "method.ppo.critic_hidden_dims=[32]"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    summary = json.loads((out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert summary["iterations"] == 2 and (out / "learning_curve.png").exists()
    assert list((tmp_path / "outputs" / "train").glob("learning_curve-*/run.json"))


def test_cold_after_physics_script_times_each_situation(tmp_path):
    """benchmarks/cold_after_physics.py: the NaN guard and the state read, in each of its four situations, as
    positive medians in its JSON."""
    script = SCRIPT.parent / "cold_after_physics.py"
    out = tmp_path / "cold.json"
    r = subprocess.run([sys.executable, str(script), "--num-envs", "4", "--repeats", "2", "--json", str(out),
                        "sim.nthread=1"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    medians = json.loads(out.read_text())["median_us"]
    situations = ["after_physics", "after_same_ops_on_other_data", "after_numpy_read", "hot"]
    assert {k: list(v) for k, v in medians.items()} == {"nan_guard": situations, "read_state": situations}
    assert all(t > 0 for v in medians.values() for t in v.values())
    assert "after_physics" in r.stdout
