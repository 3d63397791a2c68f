"""``robonaldo reproduce``: every Table-1 row's training chain, its evaluations and the report, as a job graph.

The plan is data from the rows (``conf/experiment/``): one train job per (seed, chain prefix), so rows that share
a parent share its run (one Stage 1 per seed for every row that starts with it); one eval job per (row, seed); one
report. Levels run in order (train depth 1, 2, 3, then the evals); each level is one Hydra multirun over its jobs,
each written as a config of a ``plan`` group (``+plan=job0,job1,...``), run by Hydra's launcher (joblib locally,
submitit locally or on SLURM). Finished jobs are found by lineage, never by file times: a train job is
done when the one training of its chain, seed, motion and train.experiment has reached its iterations (an
unfinished one is resumed), an eval job when an eval of that exact checkpoint, regime, seed and size exists, so
a killed reproduce continues where it stopped.
"""

from __future__ import annotations

import datetime
import json
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from robonaldo.core import jsonio
from robonaldo.lineage import runs
from robonaldo.core.chain import chain_key, describe_chain, unbuilt_steps
from robonaldo.lineage.experiments import table_rows

TABLES = {"main": "Table 1, \"Simulation results and ablations\" (conf/experiment/)"}
LAUNCHERS = {"basic": "basic", "joblib": "joblib", "submitit_local": "submitit_local",
             "submitit_slurm": "submitit_slurm"}


class ReproduceError(RuntimeError):
    pass


@dataclass
class TrainJob:
    key: tuple                 # (seed, chain prefix)
    seed: int
    chain: tuple               # ((stage, method, ablation), ...) from the root
    rows: list = field(default_factory=list)
    budget: int = 1            # train.max_iterations x budget (a one-step baseline: the stages it replaces)

    @property
    def level(self) -> int:
        return len(self.chain)

    @property
    def parent(self) -> Optional[tuple]:
        return (self.seed, self.chain[:-1]) if len(self.chain) > 1 else None

    @property
    def name(self) -> str:
        return f"seed {self.seed}: {describe_chain([dict(zip(('stage', 'method', 'ablation'), s)) for s in self.chain])}"

    def overrides(self) -> list[str]:
        """The job's own overrides (its parent, once trained, is added as ``init_from``)."""
        stage, method, ablation = self.chain[-1]
        out = [f"stage={stage}", f"method={method}", f"ablation={ablation}", f"seed={self.seed}"]
        return out + (["stage.init_from_stage=null"] if self.parent is None else [])


@dataclass
class EvalJob:
    row: str
    regime: str
    seed: int
    train: tuple               # the TrainJob key whose checkpoint it evaluates


@dataclass
class Plan:
    table: str
    rows: list
    seeds: list
    train: dict                # key -> TrainJob, in level order
    evals: list
    overrides: list            # given to every train and eval job
    compose: Callable          # overrides -> the typed Config (the CLI layer's composition)
    groups: set                # the config groups (a job's group choices become defaults-list overrides)

    def levels(self) -> list[list[TrainJob]]:
        depth = max((j.level for j in self.train.values()), default=0)
        return [[j for j in self.train.values() if j.level == d] for d in range(1, depth + 1)]


def make_plan(compose: Callable, groups: set, table: str = "main", rows: Optional[list[str]] = None, seeds: int = 3,
              overrides: Optional[list[str]] = None) -> Plan:
    """The job graph of ``rows`` (default: every row of ``table``) over seeds 0..seeds-1; ``compose`` and ``groups``
    come from the CLI layer (robonaldo.cli.compose), which alone composes configs."""
    if table not in TABLES:
        raise ReproduceError(f"table={table}: known tables: {sorted(TABLES)}")
    if seeds < 1:
        raise ReproduceError(f"seeds={seeds}: at least one training seed")
    registry = {r.row: r for r in table_rows()}
    chosen = list(registry) if not rows else rows
    unknown = [r for r in chosen if r not in registry]
    if unknown:
        raise ReproduceError(f"rows {unknown} are not rows of {TABLES[table]}; rows: {list(registry)}")
    for r in chosen:
        missing = unbuilt_steps(registry[r].chain)
        if missing:
            raise ReproduceError(f"row {r} needs {', '.join(missing)}, which is not implemented")
    train: dict = {}
    evals = []
    for seed in range(seeds):
        for r in chosen:
            key = chain_key(registry[r].chain)
            for depth in range(1, len(key) + 1):
                k = (seed, key[:depth])
                budget = registry[r].chain[depth - 1].budget
                job = train.setdefault(k, TrainJob(k, seed, key[:depth], budget=budget))
                if job.budget != budget:
                    raise ReproduceError(f"rows disagree on the budget of {job.name}: {job.budget} vs {budget}")
                if depth == len(key):
                    job.rows.append(r)
            evals.append(EvalJob(r, registry[r].regime, seed, (seed, key)))
    ordered = dict(sorted(train.items(), key=lambda kv: (len(kv[0][1]), kv[0][0], chosen.index(kv[1].rows[0])
                                                          if kv[1].rows else 0)))
    return Plan(table, chosen, list(range(seeds)), ordered, evals, list(overrides or []), compose, set(groups))


# --- what each job costs ----------------------------------------------------------------------------------------

def config_overrides(overrides: list[str]) -> list[str]:
    """The overrides of the run's config (Hydra's own, ``hydra.*``, go to the launcher)."""
    return [o for o in overrides if not o.startswith("hydra")]


def job_config(plan: Plan, job: TrainJob):
    """The job's config: the plan's overrides, the job's, and its budget in iterations."""
    import dataclasses

    cfg = plan.compose([*config_overrides(plan.overrides), *job.overrides()])
    return dataclasses.replace(cfg, train=dataclasses.replace(cfg.train,
                                                              max_iterations=cfg.train.max_iterations * job.budget))


def train_env_steps(cfg) -> int:
    """Env steps of a training run: iterations x worlds x steps per iteration."""
    return cfg.train.max_iterations * cfg.env.num_envs * cfg.method.ppo.num_steps_per_env


def eval_env_steps(cfg) -> int:
    """At most episodes x the episode's control steps."""
    return cfg.eval.episodes * int(round(cfg.env.episode_length_s / (cfg.sim.timestep * cfg.sim.decimation)))


def bench_throughput(bench: Optional[Path]) -> Optional[dict]:
    """The PPO-iteration and env-step throughput of a ``robonaldo bench`` run (``bench.json``): the given file or
    the newest under ``outputs/bench``; None when there is none."""
    if bench is None:
        found = sorted(Path("outputs/bench").rglob("bench.json"), key=lambda p: p.as_posix())
        if not found:
            return None
        bench = found[-1]
    try:
        data = json.loads(Path(bench).read_text())
        return {"file": str(bench), "num_envs": data["num_envs"],
                "train": data["rows"]["ppo_iteration"]["env_steps_per_s"],
                "eval": data["rows"]["env_step"]["env_steps_per_s"]}
    except (OSError, KeyError, json.JSONDecodeError) as e:
        raise ReproduceError(f"bench={bench}: not a bench.json of robonaldo bench ({type(e).__name__}: {e})") from None


def _duration(seconds: Optional[float]) -> str:
    if seconds is None:
        return "?"
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{seconds / size:.1f} {unit}"
    return f"{seconds:.0f} s"


def describe(plan: Plan, throughput: Optional[dict], root: Optional[Path] = None, out: Optional[Path] = None) -> str:
    """The job graph (``--dry-run``): each level's jobs with their overrides, parent, env steps and an estimated
    time at the bench's measured throughput; with ``root``, what lineage says is done."""
    lines = [f"reproduce table={plan.table}: {len(plan.rows)} rows x {len(plan.seeds)} seeds -> {len(plan.train)} train "
             f"jobs in {len(plan.levels())} levels, {len(plan.evals)} eval jobs, 1 report"]
    base = plan.compose(config_overrides(plan.overrides))
    lines.append(f"scale: {base.scale.name} ({base.env.num_envs} worlds; the paper's: {base.env.paper_num_envs} worlds "
                 f"x {base.train.paper_iterations} iterations per stage); jobs continue only runs of this scale")
    if throughput:
        lines.append(f"throughput ({throughput['file']}, {throughput['num_envs']} worlds): PPO iteration "
                     f"{throughput['train']:,.0f} env steps/s, env step {throughput['eval']:,.0f} env steps/s")
    else:
        lines.append("throughput: no bench.json (run `robonaldo bench` or pass bench=PATH): times are ?")
    cache: dict = {}
    ids = {k: f"T{i + 1}" for i, k in enumerate(plan.train)}
    total_steps, total_s = 0, 0.0
    for d, level in enumerate(plan.levels(), 1):
        lines.append(f"level {d}: train, {len(level)} jobs")
        for job in level:
            step = job.chain[-1]
            if step not in cache:
                cache[step] = job_config(plan, job)
            cfg = cache[step]
            n = train_env_steps(cfg)
            secs = n / throughput["train"] if throughput else None
            total_steps += n
            total_s += secs or 0.0
            state = ""
            if root is not None:
                status = train_status(job, cfg, root)
                state = f" [{status[0]}]"
            parent = f" after {ids[job.parent]}" if job.parent else " from a random policy"
            own = job.overrides() + ([f"train.max_iterations={cfg.train.max_iterations}"] if job.budget != 1 else [])
            lines.append(f"  {ids[job.key]} {job.name}{parent}: {' '.join(own)} | "
                         f"{cfg.train.max_iterations} it x {cfg.env.num_envs} worlds x {cfg.method.ppo.num_steps_per_env}"
                         f" = {n:,} env steps, ~{_duration(secs)}{state} | rows: {', '.join(job.rows) or '-'}")
    lines.append(f"level {len(plan.levels()) + 1}: eval, {len(plan.evals)} jobs")
    ecfg = plan.compose(config_overrides(plan.overrides))
    for e in plan.evals:
        n = eval_env_steps(ecfg)
        secs = n / throughput["eval"] if throughput else None
        total_steps += n
        total_s += secs or 0.0
        lines.append(f"  E {e.row} seed {e.seed} ({e.regime}) of {ids[e.train]}: experiment={e.row} seed={e.seed} | "
                     f"<= {ecfg.eval.episodes} episodes = {n:,} env steps, ~{_duration(secs)}")
    lines.append(f"level {len(plan.levels()) + 2}: report of the {len(plan.evals)} evals"
                 + (f" -> {out / 'report'}" if out else ""))
    lines.append(f"total: {total_steps:,} env steps, ~{_duration(total_s if throughput else None)} on one such "
                 "machine, one job at a time (the bench's worlds; other world counts scale differently)")
    return "\n".join(lines)


# --- what is done (by lineage) ----------------------------------------------------------------------------------

def trainings(job: TrainJob, cfg, root: Path) -> list:
    """The trainings (newest run of each) of the job's chain, seed, motion, train.experiment and scale (its name and
    worlds: a run of another scale, or one that records none, is never continued as this job)."""
    scale = {"name": cfg.scale.name, "num_envs": cfg.env.num_envs}   # a job continues only a run of its scale
    found = [r for r in runs.find_runs(root) if chain_key(r.chain) == job.chain and r.seed == job.seed
             and r.motion == cfg.motion.name and r.experiment.get("train") == cfg.train.experiment
             and r.record.get("scale") == scale and r.newest_checkpoint is not None]
    return runs.newest_per_training(found)


def train_status(job: TrainJob, cfg, root: Path) -> tuple[str, Optional[object]]:
    """("done", run) | ("resume", run) | ("new", None); several trainings of one chain are refused."""
    found = trainings(job, cfg, root)
    if len(found) > 1:
        raise ReproduceError(f"{job.name}: {len(found)} trainings fit under {root}, reproduce cannot tell which is "
                             "the row's: " + ", ".join(r.id for r in found))
    if not found:
        return "new", None
    run = found[0]
    return ("done" if run.iterations >= cfg.train.max_iterations else "resume"), run


def eval_done(summary_dirs: list[Path], checkpoint: Path, regime: str, seed: int, episodes: int) -> Optional[Path]:
    """An eval dir whose summary is of this checkpoint, regime, (eval) seed and size, or None."""
    want = str(Path(checkpoint).resolve())
    for d in summary_dirs:
        try:
            s = json.loads((d / "summary.json").read_text())
        except (OSError, json.JSONDecodeError):
            continue
        if (str(Path(s.get("checkpoint", "")).resolve()) == want and s.get("regime") == regime
                and s.get("seed") == seed and s.get("episodes") == episodes):
            return d
    return None


def train_step(plan: Plan, job: TrainJob, root: Path, configs: dict) -> tuple[str, Optional[object], list[str], str]:
    """The job's status by lineage (``train_status``) and, unless done, the overrides that train it: its own, its
    budget, and ``resume=true checkpoint=<run>`` or ``init_from=<its parent's run>``; with what it does, in words.
    ``configs``: the jobs' configs by chain step, filled as needed."""
    def config(j: TrainJob):
        return configs.setdefault(j.chain[-1], job_config(plan, j))

    cfg = config(job)
    status, found = train_status(job, cfg, root)
    if status == "done":
        return status, found, [], f"done ({found.id}, {found.iterations} iterations)"
    own = [*job.overrides(), *([f"train.max_iterations={cfg.train.max_iterations}"] if job.budget != 1 else [])]
    if status == "resume":
        return status, found, [*own, "resume=true", f"checkpoint={found.id}"], \
            f"resuming {found.id} at {found.iterations}/{cfg.train.max_iterations}"
    if job.parent is None:
        return status, found, own, "from a random policy"
    parent_job = plan.train[job.parent]
    pstatus, parent = train_status(parent_job, config(parent_job), root)
    if pstatus != "done":
        raise ReproduceError(f"train {job.name}: its parent {parent_job.name} is not finished")
    return status, found, [*own, f"init_from={parent.id}"], f"from {parent.id}"


def next_train_step(plan: Plan, seed: int, root: Path) -> Optional[tuple[TrainJob, list[str], str]]:
    """The first step of the plan's chain (one row) with seed ``seed`` that is not trained to its budget: the job,
    its overrides (``train_step``, as ``run`` gives them) and what it does; None when every step is done
    (``robonaldo train experiment=<row>``)."""
    jobs = [j for level in plan.levels() for j in level if j.seed == seed]
    configs: dict = {}
    for i, job in enumerate(jobs):
        status, _, overrides, what = train_step(plan, job, root, configs)
        if status != "done":
            iterations = configs[job.chain[-1]].train.max_iterations
            return job, overrides, f"step {i + 1} of {len(jobs)} of its chain ({job.name}, {iterations} iterations): {what}"
    return None


# --- running ----------------------------------------------------------------------------------------------------

def _stamp() -> str:
    return datetime.datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")


def job_file(overrides: list[str], groups: set) -> str:
    """One job as a Hydra config (``# @package _global_``): group choices as defaults-list overrides, values
    merged last (a later value of a key wins)."""
    import yaml

    choices, values = [], {}
    for o in overrides:
        key, _, value = o.partition("=")
        key = key.lstrip("+~")
        if key in groups:
            choices.append({f"override /{key}": value})
            continue
        node, *path = key.split(".")
        d = values
        for part in [node, *path][:-1]:
            d = d.setdefault(part, {})
        d[([node, *path])[-1]] = yaml.safe_load(value) if value != "" else ""
    return "# @package _global_\n" + yaml.safe_dump({"defaults": [*choices, "_self_"], **values}, sort_keys=False)


def launch(plan: Plan, command: str, jobs: list[list[str]], launcher: str, out: Path, extra: list[str]) -> None:
    """One Hydra multirun of ``robonaldo <command>``: each job is a config of the ``plan`` group in a search-path
    dir (the plan's overrides, then the job's), swept by Hydra's basic sweeper (``+plan=job0,job1,...``) and run by
    ``launcher``. Hydra's own overrides (``hydra.*``, e.g. a SLURM partition) stay on the command line."""
    level = out / "jobs" / f"{command}-{_stamp()}"
    (level / "plan").mkdir(parents=True, exist_ok=True)
    names = []
    for i, job in enumerate(jobs):
        name = f"job{i}"
        jsonio.write_text(level / "plan" / f"{name}.yaml", job_file(config_overrides(plan.overrides) + job, plan.groups))
        names.append(name)
    hydra_common = [o for o in plan.overrides if o.startswith("hydra")]
    argv = [sys.executable, "-m", "robonaldo.cli.commands", command, "-m", f"hydra.searchpath=[file://{level.resolve()}]",
            f"+plan={','.join(names)}", f"hydra/launcher={LAUNCHERS[launcher]}", *extra, *hydra_common]
    print(f"launching {len(jobs)} {command} job(s) ({level / 'plan'}): {' '.join(argv[3:])}", flush=True)
    rc = subprocess.run(argv).returncode
    if rc != 0:
        raise ReproduceError(f"robonaldo {command} exited {rc} (jobs in {level / 'plan'}); run reproduce again to "
                             "continue")


def run(plan: Plan, out: Path, launcher: str = "joblib") -> dict:
    """Train every level, evaluate every row and seed, and report; skips what lineage says is done."""
    if launcher not in LAUNCHERS:
        raise ReproduceError(f"launcher={launcher}: valid: {sorted(LAUNCHERS)}")
    base = plan.compose(config_overrides(plan.overrides))
    root = Path(base.train.runs_root)
    out.mkdir(parents=True, exist_ok=True)
    configs: dict = {}
    for d, level in enumerate(plan.levels(), 1):
        todo = []
        for job in level:
            status, _, own, what = train_step(plan, job, root, configs)
            if status == "done" or status == "resume":
                print(f"train {job.name}: {what}")
            if status != "done":
                todo.append(own)
        if todo:
            launch(plan, "train", todo, launcher, out, [])
    eval_root = out / "eval"
    done_dirs = [p.parent for p in eval_root.rglob("summary.json")] if eval_root.is_dir() else []
    todo, results = [], []
    for e in plan.evals:
        job = plan.train[e.train]
        status, found = train_status(job, configs[job.chain[-1]], root)
        if status != "done":
            raise ReproduceError(f"eval {e.row} seed {e.seed}: {job.name} is not finished")
        ckpt = found.newest_checkpoint
        d = eval_done(done_dirs, ckpt, e.regime, e.seed + base.eval.seed_offset, base.eval.episodes)
        if d is not None:
            print(f"eval {e.row} seed {e.seed}: done ({d})")
            results.append(d)
            continue
        todo.append([f"experiment={e.row}", f"checkpoint={Path(ckpt).resolve()}", f"seed={e.seed}"])
    if todo:
        launch(plan, "eval", todo, launcher, out, [f"hydra.sweep.dir={(eval_root / _stamp()).resolve()}"])
        done_dirs = [p.parent for p in eval_root.rglob("summary.json")]
        for e in plan.evals:
            job = plan.train[e.train]
            ckpt = train_status(job, configs[job.chain[-1]], root)[1].newest_checkpoint
            d = eval_done(done_dirs, ckpt, e.regime, e.seed + base.eval.seed_offset, base.eval.episodes)
            if d is None:
                raise ReproduceError(f"eval {e.row} seed {e.seed}: no summary after its job")
            if d not in results:
                results.append(d)
    from robonaldo.results.report import make_report
    from robonaldo.results.report_tables import stage_ids

    defaults = {s: plan.compose([*config_overrides(plan.overrides), f"stage={s}"]) for s in stage_ids()}
    report = make_report([str(d) for d in results], out / "report", base.report, base.scene.target_area, None,
                         stage_defaults=defaults, perception=base.deploy.perception)
    print(f"report: {out / 'report'}: rows {report['rows_with_results']}; without results: {report['rows_missing']}")
    return report
