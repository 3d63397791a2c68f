"""Fault injection ("nothing lost, nothing executed"): bounded trials on tiny CPU runs that kill,
interrupt, poison or damage ``robonaldo train``, ``eval`` and ``report``, then check what is left.

    python benchmarks/faults.py --trials 21 --seed 0 [--workdir DIR] [--out docs]

Trials (each one a few subprocesses of at most a minute on a 2-core machine):

- ``sigkill train|eval|report``: SIGKILL at a random moment of the command's working phase (from an undisturbed
  run's first new checkpoint, eval part or report file to a fifth past its last), then the same command again
  (``resume=true`` for train and eval); ``--trials`` of them, round robin over the three;
- ``sigterm|sigint mid-write``: the signal arrives while a checkpoint is being written, and again while the
  interrupt's own checkpoint is (a driver sends it from inside ``torch.save``); then ``resume=true``;
- ``sigterm|sigint random``: the signal from outside at a random moment of training; then ``resume=true``;
- ``nan state`` / ``nan rollout``: NaN in one world's qvel and sensors after a physics step (as a backend without
  MuJoCo's own reset would leave it) / before one (MuJoCo resets that world itself); training must go on;
- ``truncated|bit-flipped checkpoint|motion|eval part|episodes``: resume must skip the damaged checkpoint or
  eval part and say so; eval of the checkpoint, train on the motion, report of the episodes must refuse in one line.

Per trial: kind, recovered, work lost (iterations, eval batches), traceback seen, seconds. Prints a table and
writes ``<out>/faults.md`` and ``<out>/faults.json``. Target: all recovered, work lost at most one save interval
(train.save_interval=1: one iteration) or one eval batch, no traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from robonaldo.core import jsonio

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "robonaldo.cli.commands"]
DRIVE = [sys.executable, str(Path(__file__).resolve()), "drive"]
# tiny runs: the paper's network and PPO settings on 16 worlds, 8 steps per iteration, a checkpoint each one; one
# thread each (two threads slow every small op by milliseconds as soon as another process shares a core)
ONE_THREAD = ["sim.nthread=1", "sim.torch_threads=1"]
TRAIN = ["stage=1", "train=quick", "env.num_envs=16", "method.ppo.num_steps_per_env=8", "train.save_interval=1",
         "logger=none", "train.update_threads=1", *ONE_THREAD]
BASE_ITERATIONS = 2          # the run every train trial continues (model_0, model_1)
TRIAL_ITERATIONS = 30        # train trials continue it to this many iterations
EVAL = ["eval.episodes=24", "env.num_envs=4", *ONE_THREAD]  # 6 batches of 4 episodes
TRACEBACK = "Traceback (most recent call last)"
CHECKPOINTS = "outputs/train/*/*/model_*.pt"
TIMEOUT_S = 240


@dataclass
class Trial:
    kind: str
    recovered: bool
    lost: int                # iterations (train) or eval batches (eval); 0 where nothing can be lost
    unit: str
    traceback: bool
    seconds: float
    note: str


@dataclass
class Proc:
    rc: int
    out: str
    seconds: float
    first_s: float | None = None   # when its first new output file (of the glob ``first``) appeared
    last_s: float | None = None    # when its last one did


def run(cmd: list[str], cwd: Path, kill_at: float | None = None, sig: int = signal.SIGKILL,
        first: str | None = None) -> Proc:
    """Run ``cmd`` in ``cwd``; with ``kill_at``, send ``sig`` that many seconds after a new file matching the glob
    ``first`` appears under ``cwd`` (or after the start, without ``first``)."""
    before = set(cwd.glob(first)) if first else set()
    start = time.time()
    p = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         env={**os.environ, "PYTHONUNBUFFERED": "1", "WANDB_MODE": "offline"})
    chunks: list[str] = []
    reader = threading.Thread(target=lambda: chunks.extend(iter(p.stdout.readline, "")), daemon=True)
    reader.start()
    first_s, last_s, seen, sent = None, None, 0, False
    while p.poll() is None and time.time() - start < TIMEOUT_S:
        now = time.time() - start
        new = len(set(cwd.glob(first)) - before) if first else 1
        if new > seen:
            seen, last_s = new, (0.0 if first is None else now)
            first_s = last_s if first_s is None else first_s
        if kill_at is not None and not sent and first_s is not None and now >= first_s + kill_at:
            p.send_signal(sig)
            sent = True
        time.sleep(0.02)
    if p.poll() is None:
        p.kill()
    p.wait()
    reader.join(5)
    return Proc(p.returncode, "".join(chunks), time.time() - start, first_s, last_s)


def good_runs(root: Path):
    from robonaldo.lineage import runs

    return runs.find_runs(root)


def saved_iterations(root: Path) -> int:
    """Iterations kept: the newest good checkpoint of any run under ``root``, plus one."""
    from robonaldo.lineage import runs

    found = [c for r in runs.find_runs(root) for c in r.checkpoints]
    return max((runs.checkpoint_iteration(c) + 1 for c in found), default=0)


def logged_iterations(root: Path) -> int:
    """Iterations done by any run under ``root`` (its progress.jsonl)."""
    done = 0
    for f in root.rglob("progress.jsonl"):
        done = max([done] + [r["iteration"] + 1 for r in jsonio.read_lines(f) if "iteration" in r])
    return done


class Bench:
    """The shared base run, reference eval and report, and one method per trial kind."""

    def __init__(self, work: Path, rng: random.Random):
        self.work, self.rng, self.n = work, rng, 0
        base = work / "base"
        base.mkdir(parents=True)
        p = run([*CLI, "train", *TRAIN, f"train.max_iterations={BASE_ITERATIONS}"], base)
        self.check(p, "base training")
        self.base_root = base / "outputs" / "train"
        self.base_run = good_runs(self.base_root)[0]
        self.checkpoint = self.base_run.newest_checkpoint
        # undisturbed references: durations (the random moments are drawn from them) and outputs
        ref = work / "reference"
        ref.mkdir()
        self.copy_base(ref)
        self.train_ref = run([*CLI, "train", "resume=true", f"train.max_iterations={TRIAL_ITERATIONS}", *TRAIN], ref,
                             first=CHECKPOINTS)
        self.check(self.train_ref, "reference training")
        self.eval_ref = run([*CLI, "eval", f"checkpoint={self.checkpoint}", *EVAL], ref,
                            first="outputs/eval/*/*/episodes/part-*.parquet")
        self.check(self.eval_ref, "reference eval")
        self.eval_dir = next((ref / "outputs" / "eval").glob("*/*/summary.json")).parent
        self.report_ref = run([*CLI, "report", str(self.eval_dir), "--out", "report"], ref, first="report/*")
        self.check(self.report_ref, "reference report")
        self.report_dir = ref / "report"

    @staticmethod
    def check(p: Proc, what: str) -> None:
        if p.rc != 0:
            sys.exit(f"faults: the {what} failed (exit {p.rc}):\n{p.out[-3000:]}")

    def trial_dir(self, kind: str) -> Path:
        self.n += 1
        d = self.work / f"{self.n:02d}-{kind.replace(' ', '-')}"
        d.mkdir()
        return d

    def copy_base(self, d: Path) -> Path:
        dest = d / "outputs" / "train" / self.base_run.id
        shutil.copytree(self.base_run.dir, dest)
        return d / "outputs" / "train"

    def moment(self, p: Proc) -> float:
        """A random moment of a reference run's working phase: from its first new output file to a fifth past
        its last (train: checkpoints, eval: parts, report: files)."""
        return self.rng.uniform(0.0, 1.2 * max((p.last_s or 0.0) - (p.first_s or 0.0), 0.5))

    # -- train ---------------------------------------------------------------------------------------
    def resume_train(self, d: Path, root: Path, procs: list[Proc], iterations: int = TRIAL_ITERATIONS
                     ) -> tuple[bool, str]:
        """``resume=true`` continues from the newest good checkpoint and finishes with a good final one."""
        saved = saved_iterations(root)
        p = run([*CLI, "train", "resume=true", f"train.max_iterations={iterations}", *TRAIN], d)
        procs.append(p)
        newest = good_runs(root)[-1]
        final = newest.newest_checkpoint
        ok = (p.rc == 0 and f"at iteration {saved}" in p.out and final is not None
              and final.name == f"model_{iterations - 1}.pt" and not newest.skipped_checkpoints)
        return ok, f"resumed at iteration {saved}" if ok else f"resume exit {p.rc}: {p.out[-300:]!r}"

    def sigkill_train(self) -> Trial:
        d, t0 = self.trial_dir("sigkill train"), time.time()
        root = self.copy_base(d)
        at = self.moment(self.train_ref)
        killed = run([*CLI, "train", "resume=true", f"train.max_iterations={TRIAL_ITERATIONS}", *TRAIN], d,
                     kill_at=at, first=CHECKPOINTS)
        lost = max(logged_iterations(root) - saved_iterations(root), 0)
        procs = [killed]
        ok, note = self.resume_train(d, root, procs) if killed.rc != 0 else (True, "the run had finished")
        return self.trial("sigkill train", ok, lost, "iterations", procs, t0,
                          f"killed {at:.1f} s after its first checkpoint (exit {killed.rc}); {note}", d)

    def signal_train(self, sig: signal.Signals, mid_write: bool) -> Trial:
        kind = f"{sig.name.lower()} {'mid-write' if mid_write else 'random'}"
        d, t0 = self.trial_dir(kind), time.time()
        root = self.copy_base(d)
        args = ["train", "resume=true", f"train.max_iterations={TRIAL_ITERATIONS}", *TRAIN]
        if mid_write:  # the signal lands inside the 4th checkpoint write, a second one inside the interrupt's own
            p = run([*DRIVE, "signal", sig.name, "--at-write", "4", "--", *args], d)
        else:
            p = run([*CLI, *args], d, kill_at=self.moment(self.train_ref), sig=sig,
                    first=CHECKPOINTS)
        procs = [p]
        bad = [c for r in good_runs(root) for c, _ in r.skipped_checkpoints] + list(root.rglob(".*.partial"))
        lost = max(logged_iterations(root) - saved_iterations(root), 0)
        stopped = p.rc == 128 + int(sig) and "continue with resume=true" in p.out   # SIGINT 130, SIGTERM 143
        # a random moment after the last iteration: the run ended (its summary printed), and a signal that lands
        # while the interpreter exits ends it with the signal's default action; nothing is left to lose
        finished = "done:" in p.out and p.rc in (0, -int(sig))
        ok, note = self.resume_train(d, root, procs) if stopped else (finished, "the run had finished")
        return self.trial(kind, ok and not bad and (stopped or finished), lost, "iterations", procs, t0,
                          f"exit {p.rc}; {len(bad)} torn or partial files; {note}", d)

    def nan_train(self, before_rollout: bool) -> Trial:
        kind = "nan rollout" if before_rollout else "nan state"
        d, t0 = self.trial_dir(kind), time.time()
        iterations = 4
        p = run([*DRIVE, "nan", "--step", "12", "--world", "5", *(["--before"] if before_rollout else []), "--",
                 "train", *TRAIN, f"train.max_iterations={iterations}"], d)
        root = d / "outputs" / "train"
        rows = [r for f in root.rglob("progress.jsonl") for r in jsonio.read_lines(f)]
        counted = {k: sum(r.get(f"terminations/{k}", 0) for r in rows) for k in ("nonfinite_state", "instability")}
        finite = all(v is not None for r in rows for k, v in r.items() if k.startswith("loss_"))
        want = counted["instability"] >= 1 and (counted["nonfinite_state"] == (0 if before_rollout else 1))
        runs_ = good_runs(root)
        done = bool(runs_) and runs_[-1].newest_checkpoint is not None and \
            runs_[-1].newest_checkpoint.name == f"model_{iterations - 1}.pt"
        ok = p.rc == 0 and len(rows) == iterations and finite and want and done
        return self.trial(kind, ok, 0, "iterations", [p], t0,
                          f"exit {p.rc}; {len(rows)}/{iterations} iterations; episodes ended by nonfinite_state "
                          f"{counted['nonfinite_state']}, by instability {counted['instability']}; losses finite: "
                          f"{finite}", d)

    def damaged_checkpoint(self, damage: str) -> Trial:
        kind = f"{damage} checkpoint"
        d, t0 = self.trial_dir(kind), time.time()
        root = self.copy_base(d)
        target = good_runs(root)[0].newest_checkpoint
        harm(target, damage)
        iterations = BASE_ITERATIONS + 1
        p = run([*CLI, "train", "resume=true", f"train.max_iterations={iterations}", *TRAIN], d)
        skipped = f"skipped {target}: its sha256 does not match" in p.out
        resumed = p.rc == 0 and f"at iteration {BASE_ITERATIONS - 1}" in p.out
        e = run([*CLI, "eval", f"checkpoint={target}", *EVAL], d)
        refused = e.rc == 1 and "sha256 does not match" in e.out
        return self.trial(kind, skipped and resumed and refused, 1, "iterations", [p, e], t0,
                          f"resume skipped it: {skipped}, resumed from the one before: {resumed}; "
                          f"eval refused it in one line: {refused} ({last_line(e.out)!r})", d)

    def damaged_motion(self, damage: str) -> Trial:
        from robonaldo.motion.paths import packaged_motion_path

        kind = f"{damage} motion"
        d, t0 = self.trial_dir(kind), time.time()
        path = d / "kick.npz"
        shutil.copy(packaged_motion_path("synth_kick"), path)
        harm(path, damage)
        p = run([*CLI, "train", *TRAIN, f"motion.file={path}", "train.max_iterations=1"], d)
        ok = p.rc == 1 and "not a readable npz file" in p.out
        return self.trial(kind, ok, 0, "-", [p], t0, f"exit {p.rc}: {last_line(p.out)!r}", d)

    # -- eval ----------------------------------------------------------------------------------------
    def resume_eval(self, d: Path, procs: list[Proc]) -> tuple[bool, str]:
        """``resume=true`` finishes the eval with the episodes of an undisturbed one."""
        import pandas as pd

        p = run([*CLI, "eval", f"checkpoint={self.checkpoint}", *EVAL, "resume=true"], d)
        procs.append(p)
        found = sorted((d / "outputs" / "eval").glob("*/*/summary.json"))
        same = bool(found) and pd.read_parquet(found[-1].parent / "episodes.parquet").equals(
            pd.read_parquet(self.eval_dir / "episodes.parquet"))
        return p.rc == 0 and same, f"resume exit {p.rc}, episodes identical to an undisturbed eval: {same}"

    def sigkill_eval(self) -> Trial:
        from robonaldo.core import jsonio

        d, t0 = self.trial_dir("sigkill eval"), time.time()
        at = self.moment(self.eval_ref)
        killed = run([*CLI, "eval", f"checkpoint={self.checkpoint}", *EVAL], d, kill_at=at,
                     first="outputs/eval/*/*/episodes/part-*.parquet")
        whole = [p for p in (d / "outputs" / "eval").glob("*/*/episodes/part-*.parquet")
                 if jsonio.hash_problem(p) is None]
        finished = killed.rc == 0 or any((d / "outputs" / "eval").glob("*/*/summary.json"))
        procs = [killed]
        ok, note = self.resume_eval(d, procs)
        kept = resumed_batches(procs[-1].out)
        lost = 0 if finished else max(len(whole) - kept, 0)
        return self.trial("sigkill eval", ok, lost, "batches", procs, t0,
                          f"killed {at:.1f} s after the first batch (exit {killed.rc}), {len(whole)} batches written"
                          f"{' and the summary' if finished else ''}, {kept} kept; {note}", d)

    def damaged_part(self, damage: str) -> Trial:
        kind = f"{damage} eval part"
        d, t0 = self.trial_dir(kind), time.time()
        prev = d / "outputs" / "eval" / "day" / "killed"
        shutil.copytree(self.eval_dir, prev)
        for f in ("episodes.parquet", "episodes.parquet.sha256", "summary.json"):
            (prev / f).unlink()
        state = json.loads((prev / "eval_state.json").read_text())
        state.update(batches_done=4, finished=[0, 1, 2, 3])  # an eval killed after 4 of its 6 batches
        (prev / "eval_state.json").write_text(json.dumps(state))
        for b in (4, 5):
            (prev / "episodes" / f"part-{b:05d}.parquet").unlink()
        harm(prev / "episodes" / "part-00002.parquet", damage)
        procs: list[Proc] = []
        ok, note = self.resume_eval(d, procs)
        kept = resumed_batches(procs[-1].out)
        said = "part-00002.parquet: its sha256 does not match" in procs[-1].out
        return self.trial(kind, ok and said, 4 - kept, "batches", procs, t0,
                          f"resume said it skipped part 2: {said}, kept {kept} of 4 batches; {note}", d)

    # -- report --------------------------------------------------------------------------------------
    def sigkill_report(self) -> Trial:
        d, t0 = self.trial_dir("sigkill report"), time.time()
        at = self.moment(self.report_ref)
        cmd = [*CLI, "report", str(self.eval_dir), "--out", "report"]
        killed = run(cmd, d, kill_at=at, first="report/*")
        p = run(cmd, d)
        same = all((d / "report" / f).read_bytes() == (self.report_dir / f).read_bytes()
                   for f in ("table1.tex", "paper_comparison.csv", "report.tex")) if p.rc == 0 else False
        return self.trial("sigkill report", p.rc == 0 and same, 0, "-", [killed, p], t0,
                          f"killed {at:.1f} s after its first file (exit {killed.rc}); re-run exit {p.rc}, "
                          f"tables identical to an undisturbed report: {same}", d)

    def damaged_episodes(self, damage: str) -> Trial:
        kind = f"{damage} episodes"
        d, t0 = self.trial_dir(kind), time.time()
        ev = d / "ev"
        shutil.copytree(self.eval_dir, ev)
        harm(ev / "episodes.parquet", damage)
        p = run([*CLI, "report", str(ev), "--out", "report"], d)
        ok = p.rc == 1 and "episodes.parquet" in p.out and "re-run that eval" in p.out
        return self.trial(kind, ok, 0, "-", [p], t0, f"exit {p.rc}: {last_line(p.out)[:160]!r}", d)

    def trial(self, kind: str, ok: bool, lost: int, unit: str, procs: list[Proc], t0: float, note: str,
              d: Path) -> Trial:
        tb = any(TRACEBACK in p.out for p in procs)
        if ok and not tb and lost <= 1:
            shutil.rmtree(d, ignore_errors=True)  # failed trials are kept for inspection
        return Trial(kind, ok, lost, unit, tb, round(time.time() - t0, 1), note)


def harm(path: Path, damage: str) -> None:
    data = bytearray(path.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    else:  # one bit in the middle
        data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def last_line(out: str) -> str:
    lines = [line for line in out.strip().splitlines() if line.strip()]
    return lines[-1] if lines else ""


def resumed_batches(out: str) -> int:
    import re

    m = re.search(r"after (\d+) finished batches", out)
    return int(m.group(1)) if m else 0


# -- the drivers: a robonaldo command with a fault injected from inside ------------------------------------
def drive(argv: list[str]) -> None:
    """``drive signal SIG --at-write K -- ARGS``: SIG mid-write of the K-th checkpoint and again mid-write of the
    next one; ``drive nan --step K --world W [--before] -- ARGS``: NaN in world W's qvel and sensors after (before)
    the K-th physics step."""
    ap = argparse.ArgumentParser(prog="faults.py drive")
    ap.add_argument("fault", choices=["signal", "nan"])
    ap.add_argument("sig", nargs="?")
    ap.add_argument("--at-write", type=int, default=2)
    ap.add_argument("--step", type=int, default=10)
    ap.add_argument("--world", type=int, default=0)
    ap.add_argument("--before", action="store_true")
    split = argv.index("--")
    a, command = ap.parse_args(argv[:split]), argv[split + 1:]
    if a.fault == "signal":
        import torch

        real_save, writes, sig = torch.save, [], signal.Signals[a.sig]

        def save(obj, f, *args, **kwargs):
            writes.append(1)
            if len(writes) in (a.at_write, a.at_write + 1):
                f.write(b"\0" * 4096)  # half a file on disk when the signal lands
                os.kill(os.getpid(), sig)
                f.seek(0)
            real_save(obj, f, *args, **kwargs)

        torch.save = save
    else:
        import torch

        from robonaldo.sim.physics.cpu import CpuRolloutBackend

        real_step, steps = CpuRolloutBackend.step, []

        def step(self, ctrl):
            steps.append(1)
            poison = len(steps) == a.step
            if poison and a.before:
                self.qvel[a.world, 0] = float("nan")
            real_step(self, ctrl)
            if poison and not a.before:
                self.qvel[a.world, 0] = float("nan")
                self.sensordata[a.world] = float("nan")

        CpuRolloutBackend.step = step
    from robonaldo.cli.commands import app

    app(command, prog_name="robonaldo")


# -- the benchmark --------------------------------------------------------------------------------------------
def plan(kills: int) -> list[tuple[str, tuple]]:
    kinds = ["sigkill_train", "sigkill_eval", "sigkill_report"]
    trials = [(kinds[i % 3], ()) for i in range(kills)]
    trials += [("signal_train", (s, mid)) for mid in (True, False) for s in (signal.SIGTERM, signal.SIGINT)]
    trials += [("nan_train", (before,)) for before in (False, True)]
    for damage in ("truncated", "bit-flipped"):
        trials += [("damaged_checkpoint", (damage,)), ("damaged_motion", (damage,)), ("damaged_part", (damage,)),
                   ("damaged_episodes", (damage,))]
    return trials


def progress(items: list, desc: str):
    try:
        from tqdm import tqdm

        return tqdm(items, desc=desc, unit="trial")
    except ImportError:
        from rich.progress import track

        return track(items, description=desc)


def table(trials: list[Trial]) -> str:
    head = "| # | kind | recovered | work lost | traceback | seconds | what happened |\n|---|---|---|---|---|---|---|\n"
    return head + "".join(
        f"| {i} | {t.kind} | {'yes' if t.recovered else '**no**'} | {t.lost if t.unit == '-' else f'{t.lost} {t.unit}'}"
        f" | {'**yes**' if t.traceback else 'no'} | {t.seconds:.0f} | {t.note.replace('|', '/')} |\n"
        for i, t in enumerate(trials, 1))


def write_docs(trials: list[Trial], out: Path, args: argparse.Namespace, seconds: float) -> None:
    from robonaldo.core import jsonio

    kills = [t for t in trials if t.kind.startswith("sigkill")]
    worst = {u: max((t.lost for t in trials if t.unit == u), default=0) for u in ("iterations", "batches")}
    summary = {"trials": len(trials), "sigkill_trials": len(kills), "recovered": sum(t.recovered for t in trials),
               "tracebacks": sum(t.traceback for t in trials), "max_lost_iterations": worst["iterations"],
               "max_lost_batches": worst["batches"], "seed": args.seed, "seconds": round(seconds)}
    ok = summary["recovered"] == len(trials) and not summary["tracebacks"] and max(worst.values()) <= 1
    jsonio.make_dir(out)
    jsonio.write(out / "faults.json", {"summary": summary, "config": {
        "train": TRAIN, "base_iterations": BASE_ITERATIONS, "trial_iterations": TRIAL_ITERATIONS, "eval": EVAL},
        "trials": [asdict(t) for t in trials]})
    jsonio.write_text(out / "faults.md", f"""# Fault injection

`python benchmarks/faults.py --trials {args.trials} --seed {args.seed}` on this project's 2-core CPU machine
({summary['seconds'] / 60:.0f} min). Tiny runs: `robonaldo train {' '.join(TRAIN)}` continuing a
{BASE_ITERATIONS}-iteration run to {TRIAL_ITERATIONS} iterations (a checkpoint every iteration), `robonaldo eval
{' '.join(EVAL)}` (6 batches of 4 episodes) of its checkpoint, and `robonaldo report` of that eval. Random moments
are uniform from an undisturbed run's first new checkpoint, eval part or report file to a fifth past its last.

**{summary['recovered']}/{len(trials)} trials recovered, {summary['tracebacks']} tracebacks; at most
{worst['iterations']} iteration (save interval 1) and {worst['batches']} eval batch lost.**
{'' if ok else chr(10) + '**Target missed**: see the rows in bold.' + chr(10)}
- recovered: train resumed (`resume=true`) from the newest good checkpoint and finished with a good final one;
  eval resumed and gave the episodes of an undisturbed eval (equal tables); report re-ran to the same tables; a
  damaged file was skipped with a report (resume) or refused in one line (eval, train, report).
- work lost: iterations logged but not in a good checkpoint; eval batches written but not kept by the resume.

{table(trials)}""")


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "drive":
        return drive(sys.argv[2:])
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--trials", type=int, default=21, help="SIGKILL trials, round robin over train, eval, report")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random moments")
    ap.add_argument("--workdir", type=Path, default=None, help="where the runs go (default: a temporary folder)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs", help="where faults.md and faults.json go")
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    work = args.workdir or Path(tempfile.mkdtemp(prefix="robonaldo-faults-"))
    work.mkdir(parents=True, exist_ok=True)
    start = time.time()
    print(f"faults: runs under {work}; preparing the base run and undisturbed references", flush=True)
    bench = Bench(work, random.Random(args.seed))
    trials = []
    for name, targs in progress(plan(args.trials), "fault trials"):
        trials.append(getattr(bench, name)(*targs))
    print(table(trials))
    write_docs(trials, args.out, args, time.time() - start)
    print(f"wrote {args.out / 'faults.md'} and {args.out / 'faults.json'} ({(time.time() - start) / 60:.1f} min)")


if __name__ == "__main__":
    main()
