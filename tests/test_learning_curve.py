"""benchmarks/learning_curve.py finds its run without parsing the trainer's output (any checkout name)."""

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
