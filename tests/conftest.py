import os
import sys
import tempfile
from pathlib import Path

import pytest

# The tests never read or write the user's motion cache (~/.cache/robonaldo): a fresh one per session, holding the
# official right_kick imported from ../shared/ where it is there (motion_cache below).
os.environ["ROBONALDO_CACHE"] = tempfile.mkdtemp(prefix="robonaldo-test-cache-")

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
REFERENCE = SHARED / "reference"
PAPER = SHARED / "paper" / "RoboNaldo.tex"

# Isaac Lab breadth-first -> MuJoCo depth-first (official-robonaldo-code.md section 8)
MJ_FROM_IL = [0, 3, 6, 9, 13, 17, 1, 4, 7, 10, 14, 18, 2, 5, 8, 11, 15, 19, 21, 23, 25, 27, 12, 16, 20, 22, 24, 26, 28]
MJB_FROM_ILB = [0, 1, 4, 7, 10, 14, 18, 2, 5, 8, 11, 15, 19, 3, 6, 9, 12, 16, 20, 22, 24, 26, 28, 13, 17, 21, 23,
                25, 27, 29]


@pytest.fixture(scope="session")
def cfg():
    from robonaldo.cli.compose import compose_config

    return compose_config([])


@pytest.fixture(scope="session")
def scene(cfg):
    from robonaldo.sim.scene import build_scene

    return build_scene(cfg.robot, cfg.scene, cfg.sim)


def venv_env(**extra: str) -> dict:
    """The environment for a script run in a subprocess, with this interpreter's folder first on PATH (its
    ``python`` and ``robonaldo``, whether or not the venv is activated), and ``extra``."""
    return {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}", **extra}


def require(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"{path} not available (../shared/ sits beside the checkout in CI)")
    return path


@pytest.fixture(scope="session", autouse=True)
def motion_cache():
    """The session's motion cache, with ``right_kick`` imported from ../shared/reference/motions when present."""
    cache = Path(os.environ["ROBONALDO_CACHE"])
    source = REFERENCE / "motions" / "right_kick.npz"
    if source.is_file():
        from typer.testing import CliRunner

        from robonaldo.cli.commands import app

        r = CliRunner().invoke(app, ["motion", "import", str(source), "--order", "isaaclab"])
        assert r.exit_code == 0, r.output
    return cache
