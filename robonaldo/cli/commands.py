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

from robonaldo.cli.compose import config_groups, quote_numeric_group_choices

CONFIG_PATH = "pkg://robonaldo.conf"
HYDRA_STYLE = {"allow_extra_args": True, "ignore_unknown_options": True, "help_option_names": ["--help"]}

def groups_epilog() -> str:
    """The config groups and their options, for ``robonaldo --help``."""
    root = resources.files("robonaldo.conf")
    lines = ["Config groups (override as group=option, e.g. stage=3 ablation=no_planner):"]
    for group in sorted(config_groups()):
        options = sorted(f.name[:-5] for f in root.joinpath(group).iterdir() if f.name.endswith(".yaml"))
        lines.append(f"{group}: {', '.join(options)}")
    return "\n\n".join(lines)


app = typer.Typer(no_args_is_help=True, pretty_exceptions_show_locals=False, add_completion=False,
                  help="RoboNaldo: motion-guided curriculum RL for humanoid soccer shooting, in MuJoCo.",
                  epilog=groups_epilog())
motion_app = typer.Typer(no_args_is_help=True, help="Reference motions: import, fetch, synth, inspect.")
app.add_typer(motion_app, name="motion")
models_app = typer.Typer(no_args_is_help=True, help="Shipped models (models/): list them, ship a trained checkpoint.")
app.add_typer(models_app, name="models")

Multirun = Annotated[bool, typer.Option("--multirun", "-m", help="Sweep with the configured sweeper/launcher.")]
ShowCfg = Annotated[Optional[str], typer.Option("--cfg", "-c", help="Print the config (job|hydra|all) and exit.")]
Info = Annotated[Optional[str], typer.Option("--info", "-i", help="Hydra info (all|config|defaults|searchpath|...).")]
Resolve = Annotated[bool, typer.Option("--resolve", help="Resolve interpolations when printing --cfg.")]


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


def validate_overrides(command: str, overrides: list[str]):
    """Compose and validate as a run would (``--cfg`` prints only a valid config); returns the typed config, or
    None where Hydra's own errors (an unknown option, a sweep) are left to Hydra, which reports them."""
    from robonaldo.cli.compose import ConfigError, compose_dict, validate

    plain = [o for o in overrides if not o.startswith("-") and not o.lstrip("+~").startswith("hydra")]
    try:
        cfg = compose_dict(plain)
    except Exception:  # noqa: BLE001 - Hydra reports composition errors itself, with its options
        return None
    try:
        return validate(cfg)
    except ConfigError as e:
        fail(command, f"Config error: {e}")


def sweep_jobs(overrides: list[str]) -> int:
    """Jobs a multirun with these overrides runs side by side: joblib's ``hydra.launcher.n_jobs`` (its default -1:
    one per core), else 1."""
    from robonaldo.core import threads

    if "hydra/launcher=joblib" not in overrides:
        return 1
    n_jobs = next((o.split("=", 1)[1] for o in overrides if o.startswith("hydra.launcher.n_jobs=")), "-1")
    return threads.launcher_jobs({"_target_": "joblib", "n_jobs": int(n_jobs)})


OPENS_CHECKPOINT = ("eval", "play", "export")   # commands whose policy config is the checkpoint's


def check_override_keys(command: str, overrides: list[str]) -> None:
    """Before any work: an override that imports or calls something, or a Hydra setting outside the allowlist
    (``robonaldo.cli.overrides``), is refused; a misspelt key (``trian.max_iterations=3``), added (``+foo=1``) or
    deleted, fails naming the closest valid keys (Hydra only suggests appending it with ``+``). Group choices are
    left to Hydra, which names the valid options. A command that opens a checkpoint refuses a key of what the policy
    was trained on (``POLICY_GROUPS``): the checkpoint's value would replace it."""
    from robonaldo.core.config import POLICY_GROUPS, override_key_problem, override_value_problem
    from robonaldo.cli.overrides import PLAN_GROUP, override_problem

    groups = config_groups()
    for o in overrides:
        if problem := override_problem(o, overrides):
            fail(command, problem)
        key, sep, _ = o.partition("=")
        bare = key.lstrip("+~")
        if o.startswith("-") or bare.startswith("hydra") or bare in groups or bare == PLAN_GROUP or \
                (not sep and not o.startswith("~")):
            continue
        problem = override_key_problem(bare)
        if problem:
            fail(command, f"unknown config key {problem}")
        if problem := override_value_problem(bare, o.partition("=")[2]):
            fail(command, problem)
        if key.startswith("+") and (problem := added_term_problem(o, bare, overrides)):
            fail(command, problem)
        if command in OPENS_CHECKPOINT and bare.split(".")[0] in POLICY_GROUPS:
            fail(command, f"{bare}: {command} takes the policy's {', '.join(POLICY_GROUPS)} from its checkpoint (what "
                          "it was trained on), which would replace this override; the regime, eval, dr, sim, env and "
                          "seed keys are yours (to end episodes by falls, not the stage's terminations: "
                          "experiment.alive=fall)")


def added_term_problem(override: str, bare: str, overrides: list[str]) -> Optional[str]:
    """Why ``+<table>.<term>...`` is refused: OmegaConf builds no term config of termination, reward or observation
    from an override, so a term new to such a table (``+termination.anchor_drift.params.threshold=0.5``) fails in
    Hydra with 'dict is not a subclass of TermCfg'. None where the override composes (a new parameter of an existing
    term, a new event) or fails for another reason (Hydra reports that)."""
    from omegaconf.errors import ValidationError

    from robonaldo.cli.compose import compose_dict
    from robonaldo.core.config import term_table_of

    where = term_table_of(bare)
    if where is None:
        return None
    choices = [o for o in overrides if o.partition("=")[0].lstrip("+~") in config_groups()]
    try:
        compose_dict([*choices, override])
        return None
    except Exception as e:  # noqa: BLE001 - only OmegaConf's type error is this function's to explain
        if not isinstance(e.__cause__, ValidationError):
            return None
    table, term = where
    node = compose_dict(choices)
    for part in table.split("."):
        node = node[part]
    return (f"{override!r}: {table} has no term {term!r} (it has {', '.join(node) or 'none'}), and a term cannot be "
            f"added from the command line (OmegaConf builds no term config from an override); add it to a file of "
            f"conf/ (conf/{table.split('.')[0]}/ holds the tables), as {table}: {{{term}: {{params: {{...}}}}}}")


def row_train_step(args: list[str]) -> list[str]:
    """``robonaldo train experiment=<row>``: the overrides of the next untrained step of the row's chain (its stage,
    method, ablation, budget and parent, by lineage; as ``robonaldo reproduce`` would run it), said so; exits when
    every step is trained. Other arguments are returned as they are."""
    row = next((a.split("=", 1)[1] for a in args if a.startswith("experiment=")), "none")
    if row == "none":
        return args
    from robonaldo.cli.compose import ConfigError, compose_config
    from robonaldo.cli.reproduce import ReproduceError, config_overrides, make_plan, next_train_step

    rest = [a for a in args if not a.startswith(("experiment=", "seed="))]
    seed = int(next((a.split("=", 1)[1] for a in args if a.startswith("seed=")), "0"))
    try:
        plan = make_plan(compose_config, config_groups(), "main", [row], seed + 1, rest)
        step = next_train_step(plan, seed, Path(compose_config(config_overrides(rest)).train.runs_root))
    except (ReproduceError, ConfigError) as e:
        fail("train", e)
    if step is None:
        typer.echo(f"experiment={row}: every step of its chain is trained for seed {seed}; evaluate it with "
                   f"robonaldo eval experiment={row} seed={seed}")
        raise typer.Exit(0)
    job, overrides, what = step
    typer.echo(f"experiment={row}: {what}: robonaldo train {' '.join([*overrides, *rest])}")
    return [*rest, *overrides]


def _experiment_command(name: str, job: str, doc: str):
    def command(ctx: typer.Context, multirun: Multirun = False, cfg: ShowCfg = None, info: Info = None,
                resolve: Resolve = False):
        from robonaldo.cli import hydra_jobs

        check_override_keys(name, ctx.args)
        if cfg is not None and multirun:
            fail(name, "--cfg prints one job's config and cannot be combined with --multirun (Hydra's rule): drop -m "
                       "and the sweep's lists; hydra/launcher=joblib hydra.launcher.n_jobs=K still shows each job's "
                       "threads")
        composed = validate_overrides(name, ctx.args) if cfg is not None else None
        args = ctx.args
        if name == "train" and not multirun and cfg is None and info is None:
            args = row_train_step(args)
        argv = hydra_argv(name, args, multirun, cfg, info, resolve)
        if name == "train":
            from robonaldo.learn.train import follower_overrides

            argv += follower_overrides()   # under torchrun, ranks > 0 write nothing
        run_hydra(getattr(hydra_jobs, job), argv)
        if composed is not None and cfg in ("job", "all"):
            from robonaldo.core.threads import describe_config

            typer.echo("# " + describe_config(composed, sweep_jobs(ctx.args)))

    command.__doc__ = doc
    app.command(name, context_settings=HYDRA_STYLE)(command)


_experiment_command("train", "train_job",
                    "Train a stage. Extra args are Hydra overrides: stage=2 seed=3 env.num_envs=256; -m seed=0,1,2; "
                    "train=quick for a bounded CPU run. A stage starts from the one run of stage.init_from_stage "
                    "with its seed, method, ablation and motion (or init_from=RUN_ID|PATH).")
_experiment_command("eval", "eval_job",
                    "Evaluate a checkpoint: checkpoint=PATH|RUN_ID or experiment=<row> (its run of this seed), "
                    "regime=free_kick|moving eval.episodes=N; -m to sweep")
_experiment_command("bench", "bench_job",
                    "Throughput of raw mujoco.rollout, the physics backend (and the environment), with ratios. "
                    "Overrides: bench.num_envs=256 bench.steps=100 sim.nthread=2")


@app.command(context_settings=HYDRA_STYLE)
def play(ctx: typer.Context,
         video: Annotated[Optional[str], typer.Option(help="Write a video: out.mp4 (the video extra) or out.gif.")] = None,
         viewer: Annotated[bool, typer.Option("--viewer", help="Show MuJoCo's passive viewer (needs a display).")] = False,
         episodes: Annotated[Optional[int], typer.Option(help="Evaluation episodes to play (play.episodes, "
                                                              "default 1).")] = None,
         strip: Annotated[Optional[str], typer.Option(help="Write frames of the first episode side by side: out.png "
                                                           "(play.strip_steps=[...] picks them).")] = None):
    """Watch a policy: checkpoint=PATH|RUN_ID or experiment=<row> (and regime=...), rendered offscreen with the ball,
    its trail and the target (MUJOCO_GL=egl on a headless machine), or in the viewer; prints each episode's metrics.
    'play.where=[alive,contact]' play.worlds=64: only the episodes where those hold, and how many were tried."""
    from robonaldo.cli import hydra_jobs

    check_override_keys("play", ctx.args)
    extra = ([] if episodes is None else [f"play.episodes={episodes}"]) + (["play.viewer=true"] if viewer else [])
    if video is not None:
        extra.append(f"play.video='{video}'")
    if strip is not None:
        extra.append(f"play.strip='{strip}'")
    run_hydra(hydra_jobs.play_job, hydra_argv("play", [*ctx.args, *extra]))


@app.command(context_settings=HYDRA_STYLE)
def export(ctx: typer.Context,
           out: Annotated[Path, typer.Option("--out", "-o", help="The ONNX file to write.")] = Path("policy.onnx"),
           joint_order: Annotated[str, typer.Option("--joint-order", help="mujoco (depth-first, this project) | "
                                                    "isaaclab (breadth-first, the official deploy stack).")] = "mujoco"):
    """Export checkpoint=PATH|RUN_ID's actor (with its observation normaliser, deterministic mean action) to ONNX
    with the deploy metadata, and check onnxruntime against torch on recorded observations."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.results.evaluation import EvalError
    from robonaldo.deploy.export import DeployError, export_onnx
    from robonaldo.lineage.runs import CheckpointMismatch, LineageError, UnsafeCheckpoint

    from robonaldo.task.implemented import InvalidCombination, NotImplementedFeature
    from robonaldo.motion.format import MotionFormatError

    check_override_keys("export", ctx.args)
    try:
        result = export_onnx(compose_config(ctx.args), out, joint_order)
    except (DeployError, EvalError, CheckpointMismatch, LineageError, UnsafeCheckpoint, MotionFormatError,
            InvalidCombination, NotImplementedFeature) as e:
        fail("export", e)
    typer.echo(f"exported {result['checkpoint']} -> {result['onnx']} ({result['joint_order']} joint order, "
               f"obs {result['obs_dim']}, normaliser {'in' if result['normaliser'] else 'off'})")
    typer.echo(f"parity: max |onnxruntime - torch| = {result['parity_max_abs']:.2e} over {result['observations']} "
               f"recorded observations")


@app.command(context_settings=HYDRA_STYLE)
def sim2sim(ctx: typer.Context,
            policy: Annotated[Path, typer.Argument(help="An ONNX policy of robonaldo export, or models:NAME.")],
            out: Annotated[Optional[Path], typer.Option(help="Output directory (default: outputs/sim2sim/<time>).")] = None,
            video: Annotated[Optional[str], typer.Option(help="Video of one trial (deploy.trials.video_trial): .mp4 "
                                                              "(the video extra) or .gif; 'none' for no video. "
                                                              "Default: <out>/trial.gif (no extra needed).")] = None):
    """The hardware protocol in simulation: the exported policy through the deploy loop (sensors, 10 Hz perception
    with a Kalman filter, warm-up, stand/policy/damping), free kicks at left/centre/right targets and moving-ball
    passes (deploy.trials.*, deploy.perception.enabled=false for perfect perception); writes the trials CSV
    (robonaldo report --trials), the hardware table and a trial video."""
    import datetime

    from robonaldo.cli.compose import compose_config
    from robonaldo.deploy.export import DeployError, read_policy_file
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.deploy.play import PlayError
    from robonaldo.sim.render import RenderUnavailable
    from robonaldo.deploy.sim2sim import run_sim2sim

    check_override_keys("sim2sim", ctx.args)
    if str(policy).startswith("models:"):   # a shipped model's policy.onnx
        from robonaldo.lineage.models import ShipError, onnx_of

        try:
            policy = onnx_of(str(policy)[len("models:"):], Path(compose_config([]).train.models_root))
        except ShipError as e:
            fail("sim2sim", e)
    try:
        meta = read_policy_file(policy)
        overrides = ctx.args if any(a.startswith("motion=") for a in ctx.args) else \
            [f"motion={meta.motion['name']}", *ctx.args]
        cfg = compose_config(overrides)
        out = out or Path("outputs/sim2sim") / datetime.datetime.now().strftime("%Y-%m-%d/%H-%M-%S-%f")
        chosen = None if video == "none" else Path(video) if video else out / "trial.gif"
        result = run_sim2sim(policy, cfg, out, chosen)
    except (DeployError, PlayError, RenderUnavailable, MotionFormatError) as e:
        fail("sim2sim", e)
    typer.echo(result["latex"])
    typer.echo(f"wrote {out}/trials.csv ({result['trials']} trials), hardware_table.tex, summary.json"
               + (f", {result['video']} and {result['frame']}" if "video" in result else ""))


def fail(command: str, message: object, code: int = 1) -> None:
    """Print ``robonaldo <command>: <message>`` in red on stderr and exit (no traceback)."""
    typer.secho(f"robonaldo {command}: {message}", err=True, fg="red")
    raise typer.Exit(code=code)


DEFAULT_RESULTS = ("outputs", "multirun")   # robonaldo report with no arguments reads these of the current folder


@app.command()
def report(results: Annotated[Optional[list[str]], typer.Argument(
               help="Eval run/sweep dirs or globs (containing summary.json); default: outputs/ and multirun/.")] = None,
           out: Annotated[Path, typer.Option(help="Output directory.")] = Path("report"),
           trials: Annotated[Optional[Path], typer.Option(help="CSV of real trials for the real-world table.")] = None):
    """LaTeX Table 1 (paper layout), ours vs the paper, heatmaps (PNG+PDF), real-world and related-work tables.
    A result enters a row when its checkpoint's lineage (stages, method, ablation) and regime are the row's."""
    from robonaldo.core import jsonio
    from robonaldo.cli.compose import compose_config
    from robonaldo.lineage.runs import models_dir
    from robonaldo.results.report import ReportError, make_report

    if not results:
        results = [d for d in DEFAULT_RESULTS if Path(d).is_dir()]
        if not results:
            fail("report", f"no results here: neither {' nor '.join(d + '/' for d in DEFAULT_RESULTS)} exists in "
                           f"{Path.cwd()}; run robonaldo eval first, or pass eval run dirs")
    from robonaldo.results.report_tables import stage_ids

    cfg = compose_config([])
    try:
        result = make_report(results, out, cfg.report, cfg.scene.target_area, trials,
                             stage_defaults={s: compose_config([f"stage={s}"]) for s in stage_ids()},
                             perception=cfg.deploy.perception, models_root=models_dir(cfg.train.models_root))
    except ReportError as e:
        fail("report", e)
    except OSError as e:
        fail("report", jsonio.write_error_message(e, "--out DIR"))
    typer.echo(f"{result['runs']} results -> rows {result['rows_with_results']}")
    typer.echo(f"rows without results (--): {', '.join(result['rows_missing'])}")
    for u in result["unmatched"]:
        typer.echo(f"fits no Table 1 row (heatmaps and CSV only): {u['name']}: {len(u['results'])} result(s), "
                   f"{u['why']}")
    typer.echo(result["latex"])
    typer.echo(f"wrote {out}/table1.tex, report.tex, paper_comparison.csv, {len(result['figures'])} heatmap files")


REPRODUCE_KEYS = {"table": "main", "rows": None, "seeds": "3", "launcher": "joblib", "out": None, "bench": None}


@app.command(context_settings=HYDRA_STYLE)
def reproduce(ctx: typer.Context,
              dry_run: Annotated[bool, typer.Option("--dry-run", help="Print the job graph and exit.")] = False):
    """Train, evaluate and report every Table-1 row: table=main [rows=a,b] [seeds=3] [launcher=joblib|basic|
    submitit_local|submitit_slurm] [out=DIR] [bench=bench.json] [OVERRIDES for every job, e.g. train=quick]. Finished
    jobs are skipped by lineage, so a killed reproduce continues; --dry-run prints the jobs, their env steps and an
    estimated time at the bench's measured throughput."""
    from robonaldo.cli.compose import ConfigError, compose_config
    from robonaldo.cli.reproduce import ReproduceError, bench_throughput, config_overrides, describe, make_plan, run

    opts, overrides = dict(REPRODUCE_KEYS), []
    for a in ctx.args:
        key, sep, value = a.partition("=")
        (opts.__setitem__(key, value) if sep and key in REPRODUCE_KEYS else overrides.append(a))
    check_override_keys("reproduce", overrides)   # they reach every job's plan file
    try:
        seeds = int(opts["seeds"])
    except ValueError:
        fail("reproduce", f"seeds={opts['seeds']}: a number of training seeds", code=2)
    out = Path(opts["out"] or f"outputs/reproduce/{opts['table']}")
    try:
        plan = make_plan(compose_config, config_groups(), opts["table"], opts["rows"].split(",") if opts["rows"] else None,
                         seeds, overrides)
        if dry_run:
            root = Path(compose_config(config_overrides(overrides)).train.runs_root)
            typer.echo(describe(plan, bench_throughput(Path(opts["bench"]) if opts["bench"] else None), root, out))
            return
        run(plan, out, opts["launcher"])
    except (ReproduceError, ConfigError) as e:
        fail("reproduce", e)


@app.command()
def runs(root: Annotated[Optional[Path], typer.Option(help="Runs root (default: train.runs_root, outputs/train).")] = None,
         as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False,
         wide: Annotated[bool, typer.Option("--wide", help="Every column (seed, ablation, motion, parent).")] = False):
    """The training runs and their lineage: stage, seed, method, ablation, motion, iterations, parent, checkpoint,
    and the values each was trained with other than conf/'s (the paper's)."""
    from robonaldo.lineage.runs import describe_deviations, run_rows

    if root is None:
        from robonaldo.cli.compose import compose_config

        root = Path(compose_config([]).train.runs_root)
    rows = run_rows(root)
    if as_json:
        from robonaldo.core import jsonio

        typer.echo(jsonio.dumps(rows, indent=2))
        return
    if not rows:
        typer.echo(f"no runs under {root}")
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"runs under {root}" + ("" if wide else " (--wide: seed, ablation, motion, parent)"))
    columns = ("id", "stage", "seed", "method", "ablation", "motion", "iterations", "parent", "newest checkpoint",
               "other than conf/")
    shown = columns if wide else ("id", "stage", "method", "iterations", "newest checkpoint", "other than conf/")
    for col in shown:
        table.add_column(col, justify="right" if col in ("stage", "seed", "iterations") else "left",
                         overflow="fold")
    for r in rows:
        parent = r["parent"] or "-"
        if r["resumed_from"]:
            parent += f" (resumes {r['resumed_from']})"
        ckpt = "-" if r["checkpoint"] is None else Path(r["checkpoint"]).name
        cells = dict(zip(columns, (r["id"], str(r["stage"]), str(r["seed"]), r["method"], r["ablation"], r["motion"],
                                   "-" if r["iterations"] is None else str(r["iterations"]), parent, ckpt,
                                   "not recorded" if r["deviations"] is None else
                                   describe_deviations(r["deviations"], limit=2) or "none")))
        table.add_row(*(cells[c] for c in shown))
    Console(width=200 if wide else None).print(table)


@models_app.command("list")
def models_list(as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False):
    """The shipped models (train.models_root): stage, motion, training scale and machine, evaluations."""
    from robonaldo.lineage import models
    from robonaldo.cli.compose import compose_config
    from robonaldo.lineage.runs import models_dir

    root = models_dir(compose_config([]).train.models_root)
    try:
        rows = models.model_rows(root)
    except models.ShipError as e:
        fail("models list", e)
    if as_json:
        from robonaldo.core import jsonio

        typer.echo(jsonio.dumps(rows, indent=2))
    else:
        typer.echo(models.markdown_table(rows) if rows else f"no model shipped in {root}")


@models_app.command("ship")
def models_ship(source: Annotated[str, typer.Argument(help="A checkpoint path, run id or models:NAME.")],
                name: Annotated[str, typer.Option(help="The model's name: checkpoint=models:NAME.")],
                eval_dirs: Annotated[Optional[list[Path]], typer.Option(
                    "--eval", help="robonaldo eval run dirs of this checkpoint, recorded with it.")] = None,
                onnx: Annotated[bool, typer.Option(help="Also export policy.onnx (the deploy extra).")] = True):
    """Copy a trained checkpoint into models/NAME/ with its hash, lineage, its training's pieces (machine,
    iterations, env steps, hours), its curve over all pieces and its evaluations; export its ONNX; rewrite
    models/README.md. The folder keeps only the newest checkpoint."""
    from robonaldo.lineage import models
    from robonaldo.cli.compose import compose_config, paper_deviations
    from robonaldo.deploy.export import DeployError, export_onnx
    from robonaldo.cli.hydra_jobs import user_error_types
    from robonaldo.lineage.runs import models_dir, resolve_reference

    cfg = compose_config([])
    root = models_dir(cfg.train.models_root)
    try:
        ckpt = Path(resolve_reference(source, Path(cfg.train.runs_root), root)["checkpoint"])
        shipped = models.ship(ckpt, name, root, models.paper_env_steps(cfg), tuple(eval_dirs or ()), paper_deviations)
        typer.echo(f"shipped {ckpt} -> {shipped}")
        if onnx:
            out = shipped.parent / models.ONNX
            result = export_onnx(compose_config([f"checkpoint={shipped}"]), out, "mujoco")
            models.record_onnx(shipped.parent, out, result)
            typer.echo(f"exported {out} (parity {result['parity_max_abs']:.2e})")
    except (models.ShipError, DeployError, *user_error_types()) as e:
        fail("models ship", e)
    except OSError as e:
        from robonaldo.core import jsonio

        fail("models ship", jsonio.write_error_message(e, "train.models_root"))
    typer.echo(models.markdown_table(models.model_rows(root)))


@models_app.command("average")
def models_average(source: Annotated[str, typer.Argument(help="A run id or dir (its newest checkpoints), or a "
                                                            "checkpoint of a run (the checkpoints up to it).")],
                   last: Annotated[int, typer.Option(help="How many checkpoints, on the run's save interval.")] = 8):
    """Average the weights of a run's last checkpoints into one (stochastic weight averaging; not in the paper),
    recorded in its lineage as trained otherwise than conf/. Evaluate it, then ship it like any checkpoint."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.cli.hydra_jobs import user_error_types
    from robonaldo.lineage import averaging
    from robonaldo.lineage.runs import checkpoint_iteration, models_dir, resolve_reference

    cfg = compose_config([])
    try:
        ref = resolve_reference(source, Path(cfg.train.runs_root), models_dir(cfg.train.models_root))
        ckpt = Path(ref["checkpoint"])
        upto = checkpoint_iteration(ckpt) if Path(source).is_file() else None
        found = averaging.members(ckpt.parent, last, upto)
        out = averaging.average(found)
    except (averaging.AverageError, *user_error_types()) as e:
        fail("models average", e)
    except OSError as e:
        from robonaldo.core import jsonio

        fail("models average", jsonio.write_error_message(e, "the run dir"))
    typer.echo(f"averaged {len(found)} checkpoints of {ckpt.parent} "
               f"({', '.join(str(checkpoint_iteration(p)) for p in found)}) -> {out}\n"
               f"next: robonaldo eval checkpoint={out} ..., then robonaldo models ship {out} --name NAME --eval ...")


@app.command()
def experiments(root: Annotated[Path, typer.Option(help="Where runs and results are (outputs/).")] = Path("outputs"),
                as_json: Annotated[bool, typer.Option("--json", help="Print JSON instead of a table.")] = False):
    """The rows of Table 1 and their status: trainable (or what is missing), the trained lineages of the row's chain
    (every seed; the iterations and env steps of each lineage's last stage), eval results placed in the row."""
    from robonaldo.results.status import experiment_status

    rows = experiment_status(root)
    if as_json:
        from robonaldo.core import jsonio

        typer.echo(jsonio.dumps(rows, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"Table 1 rows (runs and results under {root})")
    for col in ("order", "row", "regime", "chain", "status", "trained lineages (iterations, env steps)", "results"):
        table.add_column(col, overflow="fold")
    for r in rows:
        done = ", ".join(f"{t['iterations']} it" + (f" / {t['env_steps']:.2g}" if t["env_steps"] else "")
                         for t in r["training"])
        table.add_row(str(r["order"]), r["row"], r["regime"], r["chain"], r["status"],
                      f"{r['trained_lineages']}" + (f" ({done})" if done else ""), str(r["results"]))
    Console(width=200).print(table)


def write_scene(cfg, out: Optional[Path]) -> dict:
    from robonaldo.sim.scene import build_scene

    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(scene.spec.to_xml())
    return scene.summary()


@app.command()
def scene(out: Annotated[Optional[Path], typer.Option("--out", "-o", help="Write the compiled scene as MJCF XML.")] = None,
          overrides: Annotated[Optional[list[str]], typer.Argument(help="Hydra overrides (robot.*, scene.*, sim.*).")] = None):
    """Compose the G1 soccer scene, print a summary, optionally write it as XML for MuJoCo's viewer."""
    from robonaldo.cli.compose import compose_config

    summary = write_scene(compose_config(overrides or []), out)
    for k, v in summary.items():
        typer.echo(f"{k:>16}: {v}")
    if out is not None:
        typer.echo(f"wrote {out}")


def motion_defaults() -> dict:
    """What the motion tools label and place by default, from conf: stage 3's ``planner.tau_kick`` (the
    paper's, for the official motion), ``robot.kick_foot``, and the scene configs."""
    from robonaldo.cli.compose import compose_config

    cfg = compose_config(["stage=3"])
    return {"tau_kick": cfg.stage.planner.tau_kick, "kick_foot": cfg.robot.kick_foot, "robot": cfg.robot,
            "scene": cfg.scene, "sim": cfg.sim,
            "import": {"kick_foot": cfg.robot.kick_foot, "soft_limit_factor": cfg.robot.soft_joint_limit_factor,
                       "ball_radius": cfg.scene.ball_radius}}


@motion_app.command("import")
def motion_import(
    file: Annotated[Path, typer.Argument(help="Official motion .npz or retargeted .csv.")],
    order: Annotated[str, typer.Option(help="Order of the file: isaaclab (breadth-first) | mujoco.")] = "isaaclab",
    fps: Annotated[Optional[float], typer.Option(help="Frame rate of a CSV (required for a CSV; the official "
                                                      "reference CSV is 50), resampled to 50 Hz.")] = None,
    out: Annotated[Optional[Path], typer.Option(help="Output .npz (default: <cache>/motions/<name>.npz).")] = None,
    name: Annotated[Optional[str], typer.Option(help="Motion name (default: the file stem).")] = None,
    tau_kick: Annotated[Optional[int], typer.Option(help="Locomotion-to-kick frame (default: stage 3's).")] = None,
):
    """Import a reference motion (official npz or retargeted CSV): MuJoCo order, 50 Hz, facing +x, FK-checked."""
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.motion.importer import import_motion, write_motion
    from robonaldo.motion.paths import cached_motion_path

    defaults = motion_defaults()
    try:
        report = import_motion(file, order, fps, **defaults["import"],
                               tau_kick=defaults["tau_kick"] if tau_kick is None else tau_kick)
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

    defaults = motion_defaults()
    try:
        path, report = fetch.fetch_official_motion(url or fetch.OFFICIAL_URL, sha256 or fetch.OFFICIAL_SHA256,
                                                   tau_kick=defaults["tau_kick"], **defaults["import"])
    except (MotionFormatError, fetch.MotionFetchError) as e:
        fail("motion fetch", e)
    for line in report.summary():
        typer.echo(line)
    typer.echo(f"wrote {path}")


@motion_app.command("synth")
def motion_synth(
    out: Annotated[Optional[Path], typer.Option(help="Output .npz (default: <cache>/motions/synth_kick_seed<N>.npz; "
                                                     "never the packaged synth_kick.npz).")] = None,
    seed: Annotated[int, typer.Option(help="0: the nominal (shipped) kick; other: jittered footsteps/strike speed.")] = 0,
):
    """Synthesize the project's own right-foot kick by IK (mink) from motion/synth_kick.yaml and check it."""
    from robonaldo.motion.checks import check_motion
    from robonaldo.motion.synth import synth_command

    from robonaldo.motion.format import MotionFormatError

    defaults = motion_defaults()
    robot, scene = defaults["robot"], defaults["scene"]
    try:
        path, motion = synth_command(out, seed, robot=robot, ball=scene.ball_nominal, ball_radius=scene.ball_radius,
                                     tau_kick=defaults["tau_kick"])
    except MotionFormatError as e:
        fail("motion synth", e)
    for line in check_motion(motion, soft_limit_factor=robot.soft_joint_limit_factor,
                             feet=list(robot.feet_bodies)).lines():
        typer.echo(line)
    typer.echo(f"wrote {path}")


@motion_app.command("inspect")
def motion_inspect(
    file: Annotated[Path, typer.Argument(help="A motion .npz (the project's format), or the name of a packaged or "
                                              "fetched motion (synth_kick, right_kick).")],
    out: Annotated[Optional[Path], typer.Option(help="Output PNG (default: <file stem>_inspect.png beside the file; "
                                                     "for a name, in the current directory).")] = None,
    ball: Annotated[Optional[str], typer.Option(help="Ball centre x,y,z in the motion's world frame "
                                                     "(default: the motion's own ball_nominal).")] = None,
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
        if not file.exists() and file.suffix == "" and file.name == str(file):  # a bare name: synth_kick
            from robonaldo.motion.paths import named_motion_path

            file, out = named_motion_path(str(file)), out or Path(f"{file}_inspect.png")
        defaults = motion_defaults()
        summary, report = inspect_file(file, out, ball_pos, render, robot_cfg=defaults["robot"],
                                       scene_cfg=defaults["scene"], sim_cfg=defaults["sim"])
    except MotionFormatError as e:
        fail("motion inspect", e)
    for line in summary.lines():
        typer.echo(line)
    typer.echo(f"wrote {report['png']} and {Path(report['png']).with_suffix('.json')}")


def main() -> None:
    app()


if __name__ == "__main__":
    main()
