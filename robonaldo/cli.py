"""The ``robonaldo`` command line: Typer commands; experiment commands dispatch to Hydra.

Experiment commands (``train``, ``eval``, ``bench``) take Hydra overrides as arguments and Hydra's flags
(``--multirun/-m``, ``--cfg job``, ``--info``); each run gets ``outputs/<command>/<date>/<time>/.hydra``.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path
from typing import Annotated, Callable, Optional

import typer

CONFIG_PATH = "pkg://robonaldo.conf"
HYDRA_STYLE = {"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": ["--help"]}

app = typer.Typer(no_args_is_help=True, pretty_exceptions_show_locals=False, add_completion=False,
                  help="RoboNaldo: motion-guided curriculum RL for humanoid soccer shooting, in MuJoCo.")
motion_app = typer.Typer(no_args_is_help=True, help="Reference motions: import, fetch, synth, inspect.")
app.add_typer(motion_app, name="motion")

Multirun = Annotated[bool, typer.Option("--multirun", "-m", help="Sweep with the configured sweeper/launcher.")]
ShowCfg = Annotated[Optional[str], typer.Option("--cfg", "-c", help="Print the config (job|hydra|all) and exit.")]
Info = Annotated[Optional[str], typer.Option("--info", "-i", help="Hydra info (all|config|defaults|searchpath|...).")]
Resolve = Annotated[bool, typer.Option("--resolve", help="Resolve interpolations when printing --cfg.")]


def config_groups() -> set[str]:
    """Names of the config groups (sub-directories of the packaged conf/)."""
    root = resources.files("robonaldo.conf")
    return {p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("_")}


def quote_numeric_group_choices(overrides: list[str], groups: set[str]) -> list[str]:
    """``stage=3`` -> ``stage="3"`` (Hydra rejects a bare number as a group option)."""
    out = []
    for ov in overrides:
        key, sep, value = ov.partition("=")
        if sep and key.lstrip("+~") in groups and value:
            parts = value.split(",")
            if any(p.strip().lstrip("-").replace(".", "", 1).isdigit() for p in parts):
                value = ",".join(f'"{p}"' if p.strip().lstrip("-").replace(".", "", 1).isdigit() else p for p in parts)
                ov = f"{key}={value}"
        out.append(ov)
    return out


def hydra_argv(job: str, overrides: list[str], multirun: bool = False, cfg: Optional[str] = None,
               info: Optional[str] = None, resolve: bool = False) -> list[str]:
    flags = (["--multirun"] if multirun else []) + (["--cfg", cfg] if cfg else []) + (["--info", info] if info else [])
    flags += ["--resolve"] if resolve else []
    passthrough = [o for o in overrides if o.startswith("-")]
    plain = [o for o in overrides if not o.startswith("-")]
    return [*flags, *passthrough, *quote_numeric_group_choices(plain, config_groups()), f"hydra.job.name={job}"]


def run_hydra(task: Callable, argv: list[str]) -> None:
    import hydra

    main = hydra.main(config_path=CONFIG_PATH, config_name="config", version_base="1.3")(task)
    saved, sys.argv = sys.argv, [sys.argv[0], *argv]
    try:
        main()
    finally:
        sys.argv = saved


def _experiment_command(name: str, task_name: str, doc: str):
    def command(ctx: typer.Context, multirun: Multirun = False, cfg: ShowCfg = None, info: Info = None,
                resolve: Resolve = False):
        from robonaldo import tasks

        run_hydra(getattr(tasks, task_name), hydra_argv(name, ctx.args, multirun, cfg, info, resolve))

    command.__doc__ = doc
    app.command(name, context_settings=HYDRA_STYLE)(command)


_experiment_command("train", "train_task",
                    "Train a stage. Extra args are Hydra overrides: stage=2 seed=3 env.num_envs=256; -m seed=0,1,2")
_experiment_command("eval", "eval_task",
                    "Evaluate a checkpoint: checkpoint=PATH regime=free_kick|moving eval.episodes=N; -m to sweep")
_experiment_command("bench", "bench_task",
                    "Throughput of raw mujoco.rollout, the physics backend (and the environment), with ratios. "
                    "Overrides: bench.num_envs=256 bench.steps=100 sim.nthread=2")


def fail(command: str, message: object, code: int = 1) -> None:
    """Print ``robonaldo <command>: <message>`` in red on stderr and exit (no traceback)."""
    typer.secho(f"robonaldo {command}: {message}", err=True, fg="red")
    raise typer.Exit(code=code)


@app.command()
def report(results: Annotated[list[str], typer.Argument(help="Eval run/sweep dirs or globs (containing summary.json).")],
           out: Annotated[Path, typer.Option(help="Output directory.")] = Path("report"),
           trials: Annotated[Optional[Path], typer.Option(help="CSV of real trials for the real-world table.")] = None):
    """LaTeX Table 1 (paper layout), ours vs the paper, heatmaps (PNG+PDF), real-world and related-work tables."""
    from robonaldo.report import ReportError, make_report

    try:
        result = make_report(results, out, trials)
    except ReportError as e:
        fail("report", e)
    typer.echo(f"{result['runs']} runs -> rows {result['rows_with_results']}")
    typer.echo(f"rows without results (--): {', '.join(result['rows_missing'])}")
    if result["not_in_table1"]:
        typer.echo(f"results that are not a Table 1 row (heatmaps and CSV only): {', '.join(result['not_in_table1'])}")
    typer.echo(result["latex"])
    typer.echo(f"wrote {out}/table1.tex, report.tex, paper_comparison.csv, {len(result['figures'])} heatmap files")


@app.command()
def scene(out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Write the compiled scene as MJCF XML.")] = None,
          overrides: Annotated[Optional[list[str]], typer.Argument(help="Hydra overrides (robot.*, scene.*, sim.*).")] = None):
    """Compose the G1 soccer scene, print a summary, optionally write it as XML for MuJoCo's viewer."""
    from robonaldo.tasks import compose_config, write_scene

    cfg = compose_config(overrides or [])
    summary = write_scene(cfg, out)
    for k, v in summary.items():
        typer.echo(f"{k:>16}: {v}")
    if out is not None:
        typer.echo(f"wrote {out}")


@motion_app.command("import")
def motion_import(
    file: Annotated[Path, typer.Argument(help="Official motion .npz or retargeted .csv.")],
    order: Annotated[str, typer.Option(help="Order of the file: isaaclab (breadth-first) | mujoco.")] = "isaaclab",
    fps: Annotated[Optional[float], typer.Option(help="Frame rate of a CSV, resampled to 50 Hz (default: 30).")] = None,
    out: Annotated[Optional[Path], typer.Option(help="Output .npz (default: <cache>/motions/<name>.npz).")] = None,
    name: Annotated[Optional[str], typer.Option(help="Motion name (default: the file stem).")] = None,
    tau_kick: Annotated[Optional[int], typer.Option(help="Locomotion-to-kick frame (default: stage 3's).")] = None,
):
    """Import a reference motion (official npz or retargeted CSV): MuJoCo order, 50 Hz, facing +x, FK-checked."""
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.motion.importer import import_motion, write_motion
    from robonaldo.motion.paths import cached_motion_path

    try:
        report = import_motion(file, order, fps, tau_kick=tau_kick)
        path = write_motion(report.motion, out or cached_motion_path(name or file.stem))
    except MotionFormatError as e:
        fail("motion import", e)
    for line in report.summary():
        typer.echo(line)
    typer.echo(f"wrote {path}")


@motion_app.command("fetch")
def motion_fetch(
    url: Annotated[Optional[str], typer.Option(help="https:// or file:// URL (default: pinned commit).")] = None,
    sha256: Annotated[Optional[str], typer.Option(help="Expected sha256 of the download (default: pinned).")] = None,
):
    """Download the official right_kick.npz at a pinned commit, verify it and import it into the cache."""
    from robonaldo.motion import fetch
    from robonaldo.motion.format import MotionFormatError

    try:
        path, report = fetch.fetch_official_motion(url or fetch.OFFICIAL_URL, sha256 or fetch.OFFICIAL_SHA256)
    except (MotionFormatError, fetch.MotionFetchError) as e:
        fail("motion fetch", e)
    for line in report.summary():
        typer.echo(line)
    typer.echo(f"wrote {path}")


@motion_app.command("synth")
def motion_synth(
    out: Annotated[Optional[Path], typer.Option(help="Output .npz (default: the packaged data/synth_kick.npz).")] = None,
    seed: Annotated[int, typer.Option(help="0: the nominal (shipped) kick; other: jittered footsteps/strike speed.")] = 0,
):
    """Synthesize the project's own right-foot kick by IK (mink) from motion/synth_kick.yaml and check it."""
    from robonaldo.motion.checks import check_motion
    from robonaldo.motion.synth import synth_command
    from robonaldo.tasks import compose_config

    path, motion = synth_command(out, seed)
    for line in check_motion(motion, compose_config([]).scene.ball_nominal).lines():
        typer.echo(line)
    typer.echo(f"wrote {path}")


@motion_app.command("inspect")
def motion_inspect(
    file: Annotated[Path, typer.Argument(help="A motion .npz (the project's format).")],
    out: Annotated[Optional[Path], typer.Option(help="Output PNG (default: <file stem>_inspect.png beside it).")] = None,
    ball: Annotated[Optional[str], typer.Option(help="Ball centre x,y,z in the motion's world frame "
                                                     "(default: scene.ball_nominal in the start frame).")] = None,
    render: Annotated[bool, typer.Option(help="Render the filmstrip (needs OpenGL: EGL, OSMesa or GLFW).")] = True,
):
    """Check a motion (limits, foot height and slide, CoM support, strike), plot it, write PNG + JSON."""
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.motion.inspect import inspect_file

    try:
        ball_pos = None if ball is None else [float(v) for v in ball.split(",")]
        if ball_pos is not None and len(ball_pos) != 3:
            raise ValueError
    except ValueError:
        fail("motion inspect", f"--ball wants x,y,z, got {ball!r}", code=2)
    try:
        summary, report = inspect_file(file, out, ball_pos, render)
    except MotionFormatError as e:
        fail("motion inspect", e)
    for line in summary.lines():
        typer.echo(line)
    typer.echo(f"wrote {report['png']} and {Path(report['png']).with_suffix('.json')}")


def main() -> None:
    app()


if __name__ == "__main__":
    main()
