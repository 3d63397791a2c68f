"""The Dockerfile, checked without a Docker daemon: what it installs, copies, runs as and runs by default (a
build needs a daemon; CI machines here have none)."""

import json
import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def instructions() -> list[tuple[str, str]]:
    text = re.sub(r"\\\n", " ", (ROOT / "Dockerfile").read_text())
    return [(line.split(None, 1)[0].upper(), line.split(None, 1)[1]) for line in text.splitlines()
            if line.strip() and not line.lstrip().startswith("#")]


def test_the_image_has_git_mesa_egl_a_user_and_a_useful_default():
    ins = instructions()
    run = " ".join(a for k, a in ins if k == "RUN")
    assert re.search(r"apt-get install .*\bgit\b", run), "rsl-rl imports git at load"
    assert "libegl1" in run and "libegl-mesa0" in run, "MuJoCo's EGL rendering needs Mesa's EGL driver"
    users = [a for k, a in ins if k == "USER"]
    assert users and users[-1] not in ("root", "0")
    cmd = json.loads(next(a for k, a in reversed(ins) if k == "CMD"))
    assert cmd[:2] == ["robonaldo", "train"] and "train=quick" in cmd
    assert any(k == "ENV" and "MUJOCO_GL=egl" in a for k, a in ins)


def test_every_copied_path_exists_and_the_installed_extras_are_declared():
    ins = instructions()
    for k, a in ins:
        if k == "COPY":
            *sources, _ = a.split()
            for s in sources:
                assert (ROOT / s).exists(), f"COPY {s}: not in the repository"
    assert "tests" in " ".join(a for k, a in ins if k == "COPY")
    extras = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"])
    installs = [a for k, a in ins if k == "RUN" and "pip install" in a]
    wanted = set(re.findall(r"\.\[([a-z,]+)\]", " ".join(installs))[0].split(","))
    assert wanted <= extras and {"video", "test"} <= wanted
