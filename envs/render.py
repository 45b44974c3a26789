"""Offscreen pictures of a task: the arm, its muscles and the task's objects and targets.

Works on a CPU-only machine: with no display, MuJoCo renders through EGL (Mesa's software
renderer), or OSMesa when `MUJOCO_GL=osmesa` is set; see `envs/__init__.py`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from envs.tasks.base import TaskSim


class SimRenderer:
    """Renders simulation `index` of a `TaskSim` from a camera framing the arm and the task."""

    def __init__(self, sim: TaskSim, width: int = 640, height: int = 480, index: int = 0):
        self.sim, self.index = sim, index
        m = sim.model
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, height)
        m.vis.headlight.ambient[:] = [0.4, 0.4, 0.4]  # the scene's one light leaves it dark
        self.data = mujoco.MjData(m)
        self.renderer = mujoco.Renderer(m, height, width)
        self.camera = mujoco.MjvCamera()
        arm = sim.arm
        # look from the front-right (camera at +x, -y) at shoulder and workspace
        self.camera.lookat[:] = (arm.shoulder + arm.workspace_center) / 2 - [0, 0, 0.1]
        self.camera.distance = 1.6
        self.camera.azimuth = 145.0
        self.camera.elevation = -20.0
        self.options = mujoco.MjvOption()
        self.options.flags[mujoco.mjtVisFlag.mjVIS_TENDON] = True

    def frame(self) -> np.ndarray:
        """The current state as an RGB image (height, width, 3), uint8."""
        sim, i, d = self.sim, self.index, self.data
        d.qpos[:] = sim.qpos[i]
        d.qvel[:] = sim.qvel[i]
        if sim.model.na:
            d.act[:] = sim.act[i]
        mujoco.mj_forward(sim.model, d)
        self.renderer.update_scene(d, self.camera, self.options)
        scene = self.renderer.scene
        for marker in sim.markers(i):
            if scene.ngeom >= scene.maxgeom:
                break
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom],
                mujoco.mjtGeom.mjGEOM_SPHERE,
                np.array([marker.radius, 0.0, 0.0]),
                np.asarray(marker.pos, dtype=float),
                np.eye(3).ravel(),
                np.asarray(marker.rgba, dtype=np.float32),
            )
            scene.ngeom += 1
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()
