"""The E3 scene: the menagerie Panda with a wrist camera, a workspace camera, a TCP and targets.

Built with :class:`mujoco.MjSpec` from the menagerie's ``scene.xml`` (Panda with hand on the
floor). Additions, all named:

* ``wrist`` camera on the ``hand`` body at ``T_hand_cam`` (SceneConfig), and a ``tcp`` site.
* ``workspace`` camera, fixed in the world.
* ``target_A/B/C``: mocap bodies carrying red, green and blue spheres, moved per episode.
* ``imagined_eye``: a mocap body with a camera of the wrist camera's intrinsics; the MuJoCo
  world model puts it at any queried c2w (its body frame *is* the camera frame).
* ``lite_*``: a light copy of every visual mesh, for cheap RGB (:mod:`alp3d_core.robot.lite`).
* ``obstacle_0..``: E3-O only (``SceneConfig.obstacles`` slots), mocap bodies carrying a thin
  cylinder (a plate) that the arm collides with; parked out of sight until an episode places
  and sizes them (:mod:`alp3d_core.robot.obstacles`).
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from alp3d_core.config import SceneConfig
from alp3d_core.errors import AssetError
from alp3d_core.frames import SEG_LABELS
from alp3d_core.geometry import lookat_xyaxes, pose
from alp3d_core.robot.assets import panda_dir
from alp3d_core.robot.lite import add_lite_visuals

__all__ = ["ARM_JOINTS", "HIDDEN_GROUP", "LABELS", "OBSTACLE_MARGIN_M", "OBSTACLE_PARK",
           "OBSTACLE_RGBA",
           "TARGET_RGBA", "E3Scene", "build_scene"]

LABELS = ("A", "B", "C")
TARGET_RGBA = {"A": (0.9, 0.1, 0.1, 1.0), "B": (0.1, 0.8, 0.2, 1.0), "C": (0.15, 0.3, 0.95, 1.0)}
OBSTACLE_RGBA = (0.93, 0.6, 0.12, 1.0)  # amber: apart from the targets' red, green and blue
OBSTACLE_PARK = (0.0, 0.0, -10.0)  # where an unused obstacle slot waits, far below the floor
OBSTACLE_MARGIN_M = 0.01  # plates push back from this distance (physics and the check alike)
ARM_JOINTS = tuple(f"joint{i}" for i in range(1, 8))
HIDDEN_GROUP = 5  # geoms moved here are drawn by no renderer (occlusion)
_ARM_BODIES = ("link1", "link2", "link3", "link4", "link5", "link6", "link7", "hand",
               "left_finger", "right_finger")


@dataclass(frozen=True, eq=False)
class E3Scene:
    """A compiled E3 model plus the ids and fixed transforms everything else needs.

    ``model`` is a template: simulators take their own copy (occlusion edits geom groups).
    """

    config: SceneConfig
    model: mujoco.MjModel
    home_q: NDArray[np.float64]  # (7,) the `home` keyframe's arm joints
    home_qpos: NDArray[np.float64]  # (nq,) the full `home` keyframe
    home_ctrl: NDArray[np.float64]  # (nu,)
    qpos_adr: NDArray[np.int64]  # (7,) qpos index of each arm joint
    dof_adr: NDArray[np.int64]  # (7,) dof index of each arm joint
    q_low: NDArray[np.float64]  # (7,) joint limits, the tighter of joint range and ctrlrange
    q_high: NDArray[np.float64]  # (7,)
    hand_body: int
    wrist_cam: int
    workspace_cam: int
    fixed_cams: dict[str, int]  # every fixed camera by name: the workspace and side cameras
    eye_mocap: int  # mocap index of imagined_eye
    eye_cam: int
    target_mocap: dict[str, int]
    target_geom: dict[str, int]
    obstacle_mocap: tuple[int, ...]  # mocap index of each obstacle slot (E3-O)
    obstacle_geom: tuple[int, ...]  # geom id of each obstacle slot
    T_hand_cam: NDArray[np.float64]  # (4, 4) wrist camera pose in the hand frame
    T_cam_tcp: NDArray[np.float64]  # (4, 4) TCP pose in the wrist camera frame
    T_hand_tcp: NDArray[np.float64]  # (4, 4)
    geom_label: NDArray[np.int16]  # (ngeom,) SEG_LABELS value of every geom
    # The simulation model episodes of this scene share (see sim_model); made on first use.
    _sim_model: list[mujoco.MjModel] = field(default_factory=list, repr=False, compare=False)

    @property
    def cameras(self) -> tuple[str, ...]:
        """Every real camera perception looks through: the wrist's, then the fixed ones."""
        return ("wrist", *self.fixed_cams)

    def camera_id(self, name: str) -> int:
        """The MuJoCo id of real camera ``name``, or a ValueError naming the cameras."""
        if name == "wrist":
            return self.wrist_cam
        if name not in self.fixed_cams:
            raise ValueError(f"unknown camera {name!r}; expected one of {self.cameras}")
        return self.fixed_cams[name]

    def sim_model(self) -> mujoco.MjModel:
        """This scene's simulation model: one private copy, reset for each episode and shared
        by the episodes of this scene one after another (copying the model costs ~25 ms, a
        tenth of a whole episode). Episodes that run at the same time need their own
        :meth:`copy_model`."""
        if not self._sim_model:
            self._sim_model.append(self.copy_model())
        return self._sim_model[0]

    def copy_model(self) -> mujoco.MjModel:
        """A private copy of the model (safe to edit, e.g. for occlusion)."""
        return copy.copy(self.model)

    def reset_model(self, model: mujoco.MjModel) -> mujoco.MjModel:
        """Undo the per-episode edits (target geom groups, obstacle sizes) on a copy."""
        for gid in self.target_geom.values():
            model.geom_group[gid] = self.model.geom_group[gid]
        for gid in self.obstacle_geom:
            model.geom_size[gid] = self.model.geom_size[gid]
            model.geom_rbound[gid] = self.model.geom_rbound[gid]
            model.geom_aabb[gid] = self.model.geom_aabb[gid]
        return model

    def new_data(self, model: mujoco.MjModel | None = None) -> mujoco.MjData:
        """MjData at the `home` keyframe, forward kinematics done."""
        m = model if model is not None else self.model
        data = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, data, 0)
        mujoco.mj_forward(m, data)
        return data

    def home_tcp(self) -> NDArray[np.float64]:
        """(3,) TCP position at the `home` keyframe."""
        data = self.new_data()
        T = np.eye(4)
        T[:3, :3] = data.xmat[self.hand_body].reshape(3, 3)
        T[:3, 3] = data.xpos[self.hand_body]
        return (T @ self.T_hand_tcp)[:3, 3]


def _build_spec(cfg: SceneConfig) -> mujoco.MjSpec:
    scene_xml = panda_dir() / "scene.xml"
    try:
        spec = mujoco.MjSpec.from_file(str(scene_xml))
    except Exception as exc:
        raise AssetError(f"could not parse {scene_xml}: {exc}") from exc
    spec.modelname = "alp3d_e3"
    spec.visual.quality.offsamples = 0  # no multisampling: the largest CPU render cost
    spec.visual.map.znear = 0.005  # the wrist camera sees a touched target 1 cm away
    if cfg.gravity_compensation:
        for name in _ARM_BODIES:
            spec.body(name).gravcomp = 1.0
    hand = spec.body("hand")
    hand.add_camera(name="wrist", pos=list(cfg.wrist_pos_in_hand),
                    quat=list(cfg.wrist_quat_in_hand), fovy=cfg.wrist_fovy_deg)
    hand.add_site(name="tcp", pos=[0.0, 0.0, cfg.tcp_offset_m], size=[0.004, 0, 0],
                  rgba=[1, 1, 0, 0.0], group=4)
    for name, pos, at in (("workspace", cfg.workspace_pos, cfg.workspace_lookat),
                          *cfg.side_cameras):
        spec.worldbody.add_camera(name=name, pos=list(pos), xyaxes=lookat_xyaxes(pos, at),
                                  fovy=cfg.workspace_fovy_deg)
    eye = spec.worldbody.add_body(name="imagined_eye", mocap=True, pos=[0, 0, 2.0])
    eye.add_camera(name="imagined", fovy=cfg.wrist_fovy_deg)
    centre = [(lo + hi) / 2 for lo, hi in zip(cfg.target_box_min, cfg.target_box_max)]
    for i, label in enumerate(LABELS):
        body = spec.worldbody.add_body(name=f"target_{label}", mocap=True,
                                       pos=[centre[0], centre[1] + 0.1 * (i - 1), centre[2]])
        body.add_geom(name=f"target_{label}", type=mujoco.mjtGeom.mjGEOM_SPHERE,
                      size=[cfg.target_radius_m, 0, 0], rgba=list(TARGET_RGBA[label]),
                      contype=0, conaffinity=0, group=0)
    for k in range(cfg.obstacles):
        body = spec.worldbody.add_body(name=f"obstacle_{k}", mocap=True, pos=list(OBSTACLE_PARK))
        # Stiff, high-priority contact that acts from OBSTACLE_MARGIN_M off the surface: a
        # finger striking a plate at 4 rad/s overshoots the contact's 4 ms time constant by
        # ~12 mm; the margin absorbs that, so the arm stops before it sinks in.
        body.add_geom(name=f"obstacle_{k}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                      size=[0.05, 0.005, 0], rgba=list(OBSTACLE_RGBA), contype=1,
                      conaffinity=1, group=0, priority=1, solref=[0.004, 1.0],
                      solimp=[0.99, 0.999, 0.001, 0.5, 2.0], margin=OBSTACLE_MARGIN_M)
    return spec


def build_scene(config: SceneConfig | None = None) -> E3Scene:
    """The compiled E3 scene for ``config`` (None: the default scene). Scenes are cached by
    the config's value within a process: equal configs give the same scene."""
    return _build_scene(config if config is not None else SceneConfig())


@functools.lru_cache(maxsize=8)
def _build_scene(cfg: SceneConfig) -> E3Scene:
    spec = _build_spec(cfg)
    add_lite_visuals(spec, spec.compile())
    model = spec.compile()
    qpos_adr = np.array([model.jnt_qposadr[model.joint(j).id] for j in ARM_JOINTS])
    dof_adr = np.array([model.jnt_dofadr[model.joint(j).id] for j in ARM_JOINTS])
    jlow = np.array([model.jnt_range[model.joint(j).id][0] for j in ARM_JOINTS])
    jhigh = np.array([model.jnt_range[model.joint(j).id][1] for j in ARM_JOINTS])
    clow, chigh = model.actuator_ctrlrange[:7, 0], model.actuator_ctrlrange[:7, 1]
    key = model.key("home")
    T_hand_cam = pose(cfg.wrist_pos_in_hand, cfg.wrist_quat_in_hand)
    T_hand_tcp = np.eye(4)
    T_hand_tcp[2, 3] = cfg.tcp_offset_m
    labels = np.full(model.ngeom, SEG_LABELS["robot"], dtype=np.int16)
    labels[model.geom("floor").id] = SEG_LABELS["floor"]
    target_geom = {lab: model.geom(f"target_{lab}").id for lab in LABELS}
    for lab, gid in target_geom.items():
        labels[gid] = SEG_LABELS[lab]
    obstacle_geom = tuple(model.geom(f"obstacle_{k}").id for k in range(cfg.obstacles))
    labels[list(obstacle_geom)] = SEG_LABELS["obstacle"]
    return E3Scene(
        config=cfg,
        model=model,
        home_q=key.qpos[qpos_adr].copy(),
        home_qpos=key.qpos.copy(),
        home_ctrl=key.ctrl.copy(),
        qpos_adr=qpos_adr,
        dof_adr=dof_adr,
        q_low=np.maximum(jlow, clow),
        q_high=np.minimum(jhigh, chigh),
        hand_body=model.body("hand").id,
        wrist_cam=model.camera("wrist").id,
        workspace_cam=model.camera("workspace").id,
        fixed_cams={n: model.camera(n).id
                    for n in ("workspace", *(c[0] for c in cfg.side_cameras))},
        eye_mocap=int(model.body_mocapid[model.body("imagined_eye").id]),
        eye_cam=model.camera("imagined").id,
        target_mocap={lab: int(model.body_mocapid[model.body(f"target_{lab}").id])
                      for lab in LABELS},
        target_geom=target_geom,
        obstacle_mocap=tuple(int(model.body_mocapid[model.body(f"obstacle_{k}").id])
                             for k in range(cfg.obstacles)),
        obstacle_geom=obstacle_geom,
        T_hand_cam=T_hand_cam,
        T_cam_tcp=np.linalg.inv(T_hand_cam) @ T_hand_tcp,
        T_hand_tcp=T_hand_tcp,
        geom_label=labels,
    )
