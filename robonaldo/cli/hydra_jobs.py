"""The Hydra job functions behind ``robonaldo train``, ``eval`` and ``bench``: each gets the composed config
of one run (module level, so that launchers can pickle them), validates it and runs in Hydra's run dir. A user
error (config, lineage, checkpoint, motion file, a folder that cannot be written) ends the job with one line on
stderr and exit 1, never a traceback; ``OutputCheck`` does so before Hydra creates an unwritable run dir."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path
from typing import Callable

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

from robonaldo.core import jsonio, threads
from robonaldo.cli.compose import ConfigError, validate
from robonaldo.core.config import Config

ELSEWHERE = "hydra.run.dir=DIR"


def refuse(command: str, message: object) -> None:
    """``robonaldo <command>: <message>`` on stderr, exit 1."""
    print(f"robonaldo {command}: {message}", file=sys.stderr, flush=True)
    raise SystemExit(1)


@contextlib.contextmanager
def user_errors(command: str, *errors: type[Exception]):
    """``errors`` and file system errors (``OSError``) end the job with one line (``refuse``)."""
    try:
        yield
    except errors as e:
        refuse(command, e)
    except OSError as e:
        refuse(command, jsonio.write_error_message(e, ELSEWHERE))


class OutputCheck(Callback):
    """Before a run or a sweep: its output folder can be created and written, or the command stops there with
    one line (Hydra would otherwise fail on it with a traceback)."""

    def on_run_start(self, config: DictConfig, **kwargs) -> None:
        check_writable(config.hydra.job.name, Path(config.hydra.run.dir))

    def on_multirun_start(self, config: DictConfig, **kwargs) -> None:
        check_writable(config.hydra.job.name, Path(config.hydra.sweep.dir))


def check_writable(command: str, folder: Path) -> None:
    with user_errors(command):
        jsonio.write_bytes(jsonio.make_dir(folder) / ".write_check", b"").unlink()


def typed(cfg: DictConfig) -> Config:
    """The validated config; an invalid one exits 1 with the offending key. Also tells the thread budget how
    many jobs the launcher runs side by side (``robonaldo.core.threads``)."""
    try:
        config = validate(cfg)
    except ConfigError as e:
        print(f"Config error: {e}", file=sys.stderr)
        raise SystemExit(1) from None
    threads.set_parallel_jobs(launcher_jobs())
    return config


def launcher_jobs() -> int:
    """Jobs this run's Hydra launcher runs side by side (1 outside a multirun)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode
    from omegaconf import OmegaConf

    hc = HydraConfig.get()
    if hc.mode != RunMode.MULTIRUN:
        return 1
    return threads.launcher_jobs(OmegaConf.to_container(hc.launcher, resolve=True))


def conf_terminations(config: Config) -> Callable[[int], dict]:
    """conf/'s terminations for eval and play, by the checkpoint's stage unless the command names one
    (``robonaldo.cli.compose.stage_terminations``)."""
    from hydra.core.hydra_config import HydraConfig

    from robonaldo.cli.compose import stage_terminations

    return stage_terminations(list(HydraConfig.get().overrides.task), config)


def run_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def user_error_types() -> tuple[type[Exception], ...]:
    """The errors a user's input or machine causes (a bad config, checkpoint, motion, missing extra or GPU): one
    line, exit 1."""
    from robonaldo.results.evaluation import EvalError
    from robonaldo.task.implemented import InvalidCombination, NotImplementedFeature
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.sim.physics import BackendUnavailable
    from robonaldo.deploy.play import PlayError
    from robonaldo.sim.render import RenderUnavailable
    from robonaldo.lineage.runs import CheckpointMismatch, LineageError, UnsafeCheckpoint

    return (BackendUnavailable, CheckpointMismatch, EvalError, InvalidCombination, LineageError, MotionFormatError,
            NotImplementedFeature, PlayError, RenderUnavailable, UnsafeCheckpoint)


@contextlib.contextmanager
def job(command: str, cfg: DictConfig):
    """A job's validated config, with its user errors as one line and its run dir removed if it holds nothing."""
    with discarded_if_empty(run_dir()), user_errors(command, *user_error_types()):
        yield typed(cfg)


def bench_job(cfg: DictConfig) -> None:
    from robonaldo.cli.bench import run_bench

    with job("bench", cfg) as config:
        run_bench(config, run_dir())


HYDRA_OWN = (".hydra", ".write_check")   # what Hydra (and OutputCheck) put in every run dir


def holds_nothing(folder: Path) -> bool:
    """A run dir with nothing but Hydra's own files, logs and empty files: a command that failed or did nothing."""
    for p in folder.rglob("*"):
        rel = p.relative_to(folder).parts
        if p.is_file() and rel[0] not in HYDRA_OWN and p.suffix != ".log" and p.stat().st_size > 0:
            return False
    return True


@contextlib.contextmanager
def discarded_if_empty(folder: Path):
    """Remove the run dir after the job when it holds nothing (``holds_nothing``): a failed or empty command leaves
    no run behind."""
    import shutil

    try:
        yield
    finally:
        if folder.is_dir() and holds_nothing(folder):
            shutil.rmtree(folder, ignore_errors=True)
            for parent in list(folder.parents)[:3]:   # the <date>/ (and sweep) folders it was alone in
                if parent == Path.cwd() or not parent.is_dir() or any(parent.iterdir()):
                    break
                parent.rmdir()


def train_job(cfg: DictConfig) -> None:
    from robonaldo.cli.compose import paper_deviations
    from robonaldo.learn.train import asdict_safe, train

    with job("train", cfg) as config:
        train(config, run_dir(), deviations=paper_deviations(asdict_safe(config)))


def play_job(cfg: DictConfig) -> None:
    from robonaldo.deploy.play import play

    with job("play", cfg) as config:
        play(config, run_dir(), conf_terminations(config))


def eval_job(cfg: DictConfig) -> None:
    from robonaldo.results.evaluation import run_eval

    with job("eval", cfg) as config:
        try:
            run_eval(config, run_dir(), conf_terminations(config))
        except KeyboardInterrupt:
            print("robonaldo eval: interrupted; the finished batches are kept: continue with resume=true",
                  file=sys.stderr, flush=True)
            raise SystemExit(130) from None
