"""``robonaldo play``: an evaluation episode of a tiny checkpoint rendered into a video, and its refusals."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from robonaldo.cli.commands import app
from robonaldo.deploy.play import PlayError, check_video_path, write_video

runner = CliRunner()
TINY = ["env.num_envs=2", "method.ppo.num_steps_per_env=4", "train.max_iterations=1", "logger=tensorboard",
        "method.ppo.actor_hidden_dims=[32]", "method.ppo.critic_hidden_dims=[32]"]


def test_a_gif_is_written_atomically_and_bad_paths_are_refused_before_any_work(tmp_path):
    frames = [np.full((8, 10, 3), i * 20, dtype=np.uint8) for i in range(5)]
    path = write_video(frames, tmp_path / "v.gif", 50.0)
    from PIL import Image

    with Image.open(path) as im:
        assert im.n_frames == 5 and im.size == (10, 8)
    assert not list(tmp_path.glob(".*tmp*"))
    with pytest.raises(PlayError, match="write .mp4 or .gif"):
        check_video_path(tmp_path / "v.avi")


def test_play_refuses_a_viewer_without_a_display_and_nothing_to_show(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    r = runner.invoke(app, ["play", "checkpoint=x.pt", "--viewer"])
    assert r.exit_code == 1 and "--viewer needs a display" in r.output and "--video out.gif" in r.output
    r = runner.invoke(app, ["play", "checkpoint=x.pt"])
    assert r.exit_code == 1 and "say what to show" in r.output


def test_a_strip_counts_its_steps_from_the_episode_start_or_from_its_first_contact(tmp_path, monkeypatch):
    from types import SimpleNamespace

    from robonaldo.deploy.play import strip_steps

    def cfg(**kw):
        return SimpleNamespace(**{"strip_steps": [], "strip_count": 3, "strip_from": "start", **kw})

    assert strip_steps(11, cfg()) == [0, 5, 10]
    assert strip_steps(11, cfg(strip_steps=[2, 20])) == [2]
    assert strip_steps(200, cfg(strip_steps=[-26, 0, 8, 60], strip_from="contact"), contact_step=176) == [150, 176, 184]
    with pytest.raises(PlayError, match="never touches the ball"):
        strip_steps(200, cfg(strip_steps=[0], strip_from="contact"), contact_step=-1)
    monkeypatch.chdir(tmp_path)   # refused before any checkpoint is looked for
    for bad, said in (("play.strip_from=kick", "valid: start, contact"), ("play.strip_from=contact", "give the offsets")):
        r = runner.invoke(app, ["play", "checkpoint=x.pt", "--strip", "s.png", bad])
        assert r.exit_code == 1 and said in r.output, r.output


@pytest.fixture
def ckpt(tmp_path, monkeypatch):
    """A tiny Stage-1 checkpoint, trained in ``tmp_path`` (the working directory); skips where nothing renders."""
    from robonaldo.sim.render import RenderUnavailable, gl_context

    try:
        gl_context(64, 64).free()
    except RenderUnavailable as e:
        pytest.skip(str(e))
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["train", "stage=1", *TINY])
    assert r.exit_code == 0, r.output
    ckpt = next((tmp_path / "outputs" / "train").rglob("model_*.pt"))
    return ckpt


def test_play_renders_an_episode_of_a_checkpoint(tmp_path, ckpt):
    r = runner.invoke(app, ["play", f"checkpoint={ckpt}", "--video", "ep.gif", "play.size=[120,160]"])
    assert r.exit_code == 0, r.output
    assert "episode 1/1:" in r.output and "video:" in r.output
    out = json.loads(next((tmp_path / "outputs" / "play").rglob("play.json")).read_text())
    from PIL import Image

    with Image.open(tmp_path / "ep.gif") as im:
        assert im.n_frames == out["episodes"][0]["steps"] and im.size == (160, 120)
    # a strip of chosen steps (one past the episode's end is left out), each tile labelled with its step
    r = runner.invoke(app, ["play", f"checkpoint={ckpt}", "--strip", "ep.png", "play.size=[120,160]",
                            "play.strip_steps=[0,2,100000]"])
    assert r.exit_code == 0, r.output
    with Image.open(tmp_path / "ep.png") as im:
        assert im.size == (2 * 160, 120)
        tiles = np.asarray(im.convert("RGB"))
    with Image.open(tmp_path / "ep.gif") as gif:
        gif.seek(0)
        first = np.asarray(gif.convert("RGB"))
    assert np.abs(tiles[40:, :160].astype(int) - first[40:].astype(int)).mean() < 8   # tile 0 is step 0 (below its label)
    assert "strip:" in r.output and "steps [0, 2]" in r.output
    r = runner.invoke(app, ["play", f"checkpoint={ckpt}", "--strip", "ep.jpg"])
    assert r.exit_code == 1 and "write .png" in r.output


def test_play_runs_worlds_side_by_side_and_shows_only_the_episodes_asked_for(tmp_path, ckpt):
    short = [f"checkpoint={ckpt}", "play.size=[60,80]", "env.episode_length_s=0.2", "play.worlds=3"]  # 10 steps

    def played(*args):
        r = runner.invoke(app, ["play", *short, "--video", "ep.gif", *args])
        assert r.exit_code == 0, r.output
        return r, json.loads(sorted((tmp_path / "outputs" / "play").rglob("play.json"))[-1].read_text())

    _, every = played("--episodes", "6")   # two batches of 3 worlds, each world's first episode
    seed = every["episodes"][0]["seed"]
    assert [(e["seed"] - seed, e["world"]) for e in every["episodes"]] == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1),
                                                                           (1, 2)]
    up = [(e["seed"], e["world"], e["steps"]) for e in every["episodes"] if e["alive"]]
    assert len(up) < 6, "every episode stayed up: the selection below would show nothing left out"
    if not up:
        pytest.skip("no tiny-policy episode stayed up for 10 steps")
    r, some = played("play.episodes=" + str(len(up)), "play.where=[alive]")   # the same episodes, the fallen left out
    assert [(e["seed"], e["world"], e["steps"]) for e in some["episodes"]] == up
    assert some["held"] == len(up) and f"{some['held']} of the {some['tried']} episodes tried held" in r.output
    from PIL import Image

    with Image.open(tmp_path / "ep.gif") as im:
        assert im.n_frames == sum(s for *_, s in up)
    r = runner.invoke(app, ["play", *short, "--video", "ep.gif", "play.where=[alive,contact]", "play.max_tries=5"])
    assert r.exit_code == 1 and "none of the 6 episodes tried had alive and contact" in r.output   # 2 batches
    r = runner.invoke(app, ["play", *short, "--video", "ep.gif", "play.where=[kicked]"])
    assert r.exit_code == 1 and "'kicked' is not an episode metric" in r.output and "success_05" in r.output
