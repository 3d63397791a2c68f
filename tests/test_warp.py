"""The MuJoCo Warp backend (sim.backend=warp) on Warp's CPU device: parity with the CPU backend, resets, per-world
model fields, buffer overflows, and the clear errors of a missing extra, a missing GPU or an unsupported field.
The first run compiles Warp's kernels (about 40 s, cached in ~/.cache/warp after that)."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from robonaldo.sim.physics import BackendUnavailable, check_device, make_backend
from robonaldo.sim.scene import reset_qpos
from tests.conftest import venv_env

N, STEPS, RESET_AT, EARLY = 4, 50, 25, 10
# Tolerances against the CPU backend (float64 C engine vs float32 Warp; Warp also keeps the solver's warm start
# across control steps, rollout does not). Over the first EARLY steps and right after the reset they are tight;
# over all 50 steps of contact-rich standing they grow (slips and contact changes amplify float32 round-off),
# so the bound there is looser. Largest differences measured are in the README ("MuJoCo Warp").
EARLY_TOL = {"qpos": 1e-4, "qvel": 1e-2, "kinematics": 1e-4, "velocities": 1e-2, "contact_force": 0.5}
RESET_TOL = {"kinematics": 1e-5, "velocities": 1e-4, "contact_force": 1e-2}
ALL_TOL = {"qpos": 5e-2, "qvel": 2.0, "kinematics": 5e-2, "velocities": 4.0, "contact_force": 400.0}  # sanity bounds


def warp_cfg(cfg, **warp):
    from robonaldo.cli.compose import compose_config

    c = compose_config(["sim=warp"])
    return dataclasses.replace(c.sim, warp=dataclasses.replace(c.sim.warp, **warp)) if warp else c.sim


@pytest.fixture(scope="module")
def mjw():
    return pytest.importorskip("mujoco_warp")


def _initial(cfg, scene, n, seed):
    g = torch.Generator().manual_seed(seed)
    q = torch.from_numpy(reset_qpos(scene, cfg.robot, cfg.scene)).repeat(n, 1)
    q[:, 7:36] += 0.05 * torch.randn(n, 29, generator=g, dtype=torch.float64)
    qd = torch.zeros(n, scene.model.nv, dtype=torch.float64)
    qd[:, 6:35] = 0.2 * torch.randn(n, 29, generator=g, dtype=torch.float64)
    # the ball 0.1 mm into the floor: resting exactly on it (distance 0) is a contact for the float64 engine and a
    # coin toss in float32 (the environment does not read that sensor)
    q[:, scene.ball_qpos.start + 2] -= 1e-4
    return q, qd


def _sensor_groups(layout):
    """Sensor columns by kind: positions and orientations, velocities, contact net forces (found counts apart)."""
    groups = {"kinematics": [], "velocities": [], "contact_force": [], "contact_found": []}
    for name, b in layout.blocks.items():
        cols = list(range(b.start, b.stop))
        if name.startswith("contact_"):
            groups["contact_found"] += cols[0::4]
            groups["contact_force"] += [c for c in cols if (c - b.start) % 4]
        elif name in ("imu_lin_acc",):
            continue  # the accelerometer reads qacc, i.e. the solver's output at its tolerance: not compared
        elif "vel" in name:
            groups["velocities"] += cols
        else:
            groups["kinematics"] += cols
    return groups


@pytest.mark.slow
def test_warp_matches_cpu_backend(cfg, scene, mjw):
    """4 worlds, 50 control steps, the same initial states and controls, a reset of two worlds in the middle and one
    world (2, started like world 0) with randomized friction: qpos, qvel and the sensors of every substep agree with
    the CPU backend within EARLY_TOL, RESET_TOL and ALL_TOL; the friction changes world 2 in both."""
    cpu = make_backend(scene, cfg.sim, N)
    gpu = make_backend(scene, warp_cfg(cfg), N, "cpu")
    q, qd = _initial(cfg, scene, N, 0)
    q[2], qd[2] = q[0], qd[0]
    q2, qd2 = _initial(cfg, scene, 2, 1)
    geoms = scene.robot_geoms
    friction = torch.as_tensor(scene.model.geom_friction[geoms]).repeat(1, 1, 1)
    friction[..., 0] = 0.3   # the DR range's lowest (conf/dr/default.yaml): the feet slip, so it shows
    g = torch.Generator().manual_seed(2)
    groups = _sensor_groups(scene.layout)
    worst = {phase: dict.fromkeys(["qpos", "qvel", *groups], 0.0) for phase in ("early", "reset", "all")}

    def compare(phase, sens_gpu, sens_cpu, state=True):
        w = worst[phase]
        if state:
            w["qpos"] = max(w["qpos"], float((gpu.qpos.double() - cpu.qpos).abs().max()))
            w["qvel"] = max(w["qvel"], float((gpu.qvel.double() - cpu.qvel).abs().max()))
        diff = (sens_gpu.double() - sens_cpu).abs()
        found = groups["contact_found"]   # whether a contact is found (the engines may count its points differently)
        diff[..., found] = ((sens_gpu[..., found] > 0) != (sens_cpu[..., found] > 0)).double()
        for kind, cols in groups.items():
            w[kind] = max(w[kind], float(diff[..., cols].max()))

    for b in (cpu, gpu):
        b.set_model_field("geom_friction", torch.tensor([2]), friction, index=geoms)
        b.reset(torch.arange(N), q, qd)
    for step in range(STEPS):
        if step == RESET_AT:
            for b in (cpu, gpu):
                b.reset(torch.tensor([1, 3]), q2, qd2)
            compare("reset", gpu.sensordata_substeps[[1, 3]], cpu.sensordata_substeps[[1, 3]], state=False)
        ctrl = q[:, 7:36] + 0.05 * torch.randn(N, 29, generator=g, dtype=torch.float64)
        ctrl[2] = ctrl[0]
        cpu.step(ctrl)
        gpu.step(ctrl)
        for phase in ("early", "all") if step < EARLY else ("all",):
            compare(phase, gpu.sensordata_substeps, cpu.sensordata_substeps)
    print("largest differences warp - cpu:", {p: {k: f"{v:.1e}" for k, v in w.items()} for p, w in worst.items()})
    torch.testing.assert_close(gpu.time.double(), cpu.time, rtol=0, atol=1e-5)  # float32 time
    for phase, tol in (("early", EARLY_TOL), ("reset", RESET_TOL), ("all", ALL_TOL)):
        for kind, bound in tol.items():
            assert worst[phase][kind] <= bound, f"{phase} {kind}: {worst[phase][kind]:.3g} > {bound}"
    assert worst["early"]["contact_found"] == 0.0 and worst["reset"]["contact_found"] == 0.0  # same contacts
    # world 2 left world 0's trajectory in both engines, by more than the engines differ
    for b in (cpu, gpu):
        assert float((b.qpos[2] - b.qpos[0]).abs().max()) > 10 * worst["early"]["qpos"]
    assert float(gpu.model_field("geom_friction")[2, geoms[0], 0]) == pytest.approx(0.3)
    assert float(gpu.model_field("geom_friction")[0, geoms[0], 0]) == pytest.approx(scene.model.geom_friction[geoms[0], 0])
    cpu.close()
    gpu.close()


def test_warp_reset_refreshes_only_its_worlds(cfg, scene, mjw):
    b = make_backend(scene, warp_cfg(cfg), 3, "cpu")
    q, qd = _initial(cfg, scene, 3, 0)
    b.reset(torch.arange(3), q, qd)
    for _ in range(2):
        b.step(q[:, 7:36])
    sens, sub, qpos = b.sensordata.clone(), b.sensordata_substeps.clone(), b.qpos.clone()
    q1 = q[:1].clone()
    q1[:, 0] += 1.0
    b.reset(torch.tensor([1]), q1, qd[:1])
    pelvis = scene.blocks["body_pos"].start
    assert torch.equal(b.sensordata[[0, 2]], sens[[0, 2]]) and torch.equal(b.sensordata_substeps[[0, 2]], sub[[0, 2]])
    assert torch.equal(b.qpos[[0, 2]], qpos[[0, 2]])
    assert float(b.sensordata[1, pelvis]) == pytest.approx(float(q1[0, 0]), abs=1e-5)
    assert torch.equal(b.sensordata_substeps[1], b.sensordata[1].expand(cfg.sim.decimation, -1))
    assert float(b.time[1]) == 0.0 and float(b.time[0]) > 0.0
    b.close()


def test_warp_buffer_overflow_is_counted_and_warned(cfg, scene, mjw):
    b = make_backend(scene, warp_cfg(cfg, nconmax=1, njmax=2, overflow_check_steps=1), 2, "cpu")
    q, qd = _initial(cfg, scene, 2, 0)
    q[:, 2] = 0.2   # the pelvis at the floor: many contacts
    b.reset(torch.arange(2), q, qd)
    with pytest.warns(RuntimeWarning, match="overflowed.*Raise sim.warp.nconmax"):
        b.step(q[:, 7:36])
    assert int(b.overflows.sum()) == 2
    b.close()


def test_warp_field_without_per_world_support_is_a_clear_error(cfg, scene, mjw):
    b = make_backend(scene, warp_cfg(cfg), 2, "cpu")
    with pytest.raises(BackendUnavailable, match="cannot vary model field 'geom_condim' per world.*sim.backend=cpu"):
        b.set_model_field("geom_condim", torch.tensor([0]), torch.ones(1, 1), index=[0])
    b.close()


def test_scene_sized_buffers_cover_a_fallen_robot(scene):
    from robonaldo.sim.physics.backend import scene_buffer_sizes

    nconmax, njmax = scene_buffer_sizes(scene.model)
    colliding = sum(1 for g in range(scene.model.ngeom) if scene.model.geom_contype[g]) - 1  # less the floor
    assert nconmax >= 2 * colliding and njmax >= 4 * nconmax // 2


def test_warp_without_the_extra_is_a_clear_error(cfg, scene, monkeypatch):
    monkeypatch.delitem(sys.modules, "robonaldo.sim.physics.mjwarp", raising=False)
    monkeypatch.setitem(sys.modules, "mujoco_warp", None)
    with pytest.raises(BackendUnavailable, match=r"needs MuJoCo Warp \(mujoco_warp is not installed\): pip install -e '.\[gpu\]'"):
        make_backend(scene, warp_cfg(cfg), 2, "cpu")


@pytest.mark.skipif(torch.cuda.is_available(), reason="a GPU is present")
def test_cuda_without_a_gpu_is_one_clear_line(tmp_path):
    with pytest.raises(BackendUnavailable, match="device=cuda but torch sees no CUDA GPU.*use device=cpu"):
        check_device("cuda")
    r = subprocess.run([sys.executable, "-m", "robonaldo.cli.commands", "bench", "sim=warp", "device=cuda",
                        f"hydra.run.dir={tmp_path}"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1
    assert "Traceback" not in r.stderr and "robonaldo bench: device=cuda but torch sees no CUDA GPU" in r.stderr


def test_gpu_check_table_reads_bench_and_curve(tmp_path):
    """benchmarks/gpu_check.sh's table from a bench.json and a curve summary (shaped as the commands write them)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from gpu_check_table import table

    row = lambda rate: {"env_steps_per_s": rate, "phys_steps_per_s": 4 * rate}  # noqa: E731
    (tmp_path / "bench").mkdir()
    (tmp_path / "curve").mkdir()
    (tmp_path / "bench" / "bench.json").write_text(json.dumps({"num_envs": 4096, "gpu_memory": {"total_peak_mib": 900.0},
        "rows": {"raw_rollout": row(1e4), "backend_step": row(5e5), "physics_only": row(6e5), "env_step": row(3e5),
                 "ppo_iteration": row(1.7e5)}}))
    (tmp_path / "curve" / "summary.json").write_text(json.dumps({"iterations": 150, "minutes": 4.0,
        "episode_length_first20": 26.0, "episode_length_last20": 90.0, "tracking_first20": 0.5,
        "tracking_last20": 2.0, "env_steps_per_s_median": 1.5e5}))
    lines = {name: (value, note) for name, value, note in table(tmp_path)}
    assert lines["env_step / physics_only"] == ("0.50", "goal >= 0.60: NOT met")
    assert lines["train-inclusive (bench ppo_iteration)"][1] == "goal >= 160,000: met"
    assert lines["train-inclusive (4-min run, median)"][1] == "goal >= 160,000: NOT met"
    assert lines["physics_only (4096 worlds)"][0] == "600,000 env steps/s"
    assert lines["GPU memory, bench peak"][0] == "900 MiB"


@pytest.mark.skipif(torch.cuda.is_available(), reason="a GPU is present")
def test_gpu_check_without_a_gpu_says_so(tmp_path):
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "gpu_check.sh"
    r = subprocess.run(["bash", str(script), str(tmp_path)], capture_output=True, text=True, timeout=60,
                       env=venv_env())
    assert r.returncode == 1 and "gpu_check: torch sees no CUDA GPU" in r.stderr, r.stderr


@pytest.mark.slow
def test_bench_on_warp_cpu_device_has_the_cpu_rows_and_physics_only(tmp_path, mjw):
    from robonaldo.cli.bench import run_bench
    from robonaldo.cli.compose import compose_config

    cfg = compose_config(["sim=warp", "device=cpu", "bench.num_envs=4", "bench.steps=2", "bench.repeats=1"])
    result = run_bench(cfg, tmp_path)
    assert list(result["rows"]) == ["raw_rollout", "backend_step", "physics_only", "env_step", "ppo_iteration"]
    assert result["backend"] == "warp" and result["ratios"]["env_step / physics_only"] > 0
    assert json.loads((tmp_path / "bench.json").read_text())["rows"]["physics_only"]["env_steps_per_s"] > 0
