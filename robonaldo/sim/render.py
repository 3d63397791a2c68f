"""Offscreen pictures of the soccer scene: one ``Renderer`` (an OpenGL context, the scene with a sky, a free
camera) for filmstrips (``motion inspect``, the Stage-3 check) and videos (``robonaldo play``).

Rendering needs an OpenGL backend. MuJoCo picks it from ``MUJOCO_GL`` when ``mujoco`` is first imported;
``gl_context`` tries the backend ``MUJOCO_GL`` names if it is set, else EGL, OSMesa, then GLFW. On a headless
machine set ``MUJOCO_GL=egl`` (Mesa) before starting Python.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np


class RenderUnavailable(RuntimeError):
    """No OpenGL backend could make an offscreen context."""


def gl_context(width: int, height: int):
    """An offscreen OpenGL context (made current) from the first backend that works."""
    import mujoco

    chosen = os.environ.get("MUJOCO_GL", "").lower().strip()
    order = [chosen] if chosen else ["egl", "osmesa", "glfw"]
    errors = []
    for backend in order:
        try:
            if backend == "egl":
                from mujoco.egl import GLContext
            elif backend == "osmesa":
                from mujoco.osmesa import GLContext
            else:
                GLContext = mujoco.GLContext
            ctx = GLContext(width, height)
            ctx.make_current()
            return ctx
        except Exception as e:  # noqa: BLE001 - any backend failure: try the next one
            errors.append(f"{backend or 'default'}: {type(e).__name__}: {e}")
    raise RenderUnavailable("no OpenGL backend for offscreen rendering (" + "; ".join(errors) + "); on a headless "
                            "machine install Mesa's EGL (libegl1) and set MUJOCO_GL=egl")


@dataclass
class Marker:
    """A sphere drawn into a frame (a ball trail point, the target)."""

    pos: tuple
    radius: float
    rgba: tuple


class Renderer:
    """RGB frames [H, W, 3] of robot states in the soccer scene of ``robot_cfg``/``scene_cfg``/``sim_cfg``."""

    def __init__(self, robot_cfg, scene_cfg, sim_cfg, size: tuple[int, int], camera: tuple[float, float, float]):
        import mujoco

        from robonaldo.sim.scene import build_scene
        from robonaldo.sim.scene.soccer import TARGET

        scene = build_scene(robot_cfg, scene_cfg, sim_cfg)
        scene.spec.add_texture(name="render_sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                               builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=[0.62, 0.76, 0.92],
                               rgb2=[0.12, 0.16, 0.24], width=256, height=1536)
        self.model = model = scene.spec.compile()  # the same layout, with a sky for the pictures
        self.robot_qpos, self.ball_qpos = scene.robot_qpos, scene.ball_qpos
        self.target_mocap = int(model.body_mocapid[model.body(TARGET).id])
        self.height, self.width = size
        model.vis.global_.offwidth, model.vis.global_.offheight = max(self.width, 640), max(self.height, 480)
        self.ctx = gl_context(model.vis.global_.offwidth, model.vis.global_.offheight)
        self.data = mujoco.MjData(model)
        self.con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self.con)
        self.scn = mujoco.MjvScene(model, maxgeom=2000)
        self.opt, self.cam = mujoco.MjvOption(), mujoco.MjvCamera()
        self.cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.cam.azimuth, self.cam.elevation, self.cam.distance = camera
        self.viewport = mujoco.MjrRect(0, 0, self.width, self.height)

    def frame(self, qpos, ball_pos, lookat, markers: list[Marker] = (), target=None) -> np.ndarray:
        """The state's picture; ``target``: where the scene's target marker goes (default: the scene's)."""
        import mujoco

        if target is not None:
            self.data.mocap_pos[self.target_mocap] = target
        self.data.qpos[self.robot_qpos] = qpos
        self.data.qpos[self.ball_qpos] = [*ball_pos, 1.0, 0.0, 0.0, 0.0]
        mujoco.mj_kinematics(self.model, self.data)
        self.cam.lookat[:] = lookat
        mujoco.mjv_updateScene(self.model, self.data, self.opt, None, self.cam, mujoco.mjtCatBit.mjCAT_ALL, self.scn)
        for m in markers:
            if self.scn.ngeom >= self.scn.maxgeom:
                break
            mujoco.mjv_initGeom(self.scn.geoms[self.scn.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE,
                                np.array([m.radius, 0, 0]), np.asarray(m.pos, dtype=float), np.eye(3).flatten(),
                                np.asarray(m.rgba, dtype=np.float32))
            self.scn.ngeom += 1
        mujoco.mjr_render(self.viewport, self.scn, self.con)
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, self.viewport, self.con)
        return np.flipud(rgb)

    def close(self) -> None:
        self.con.free()
        self.ctx.free()

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
