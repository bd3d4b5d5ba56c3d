"""Diagnostic run: per-tick log of the walking controller vs the true ground (diagnostics only)."""

import math
import pickle
import sys

import numpy as np
import pybullet as p

sys.path.insert(0, ".")
from walkctl.config import load_experiment
from walkctl.control.controller import build_controller
from walkctl.experiment import detect_fall, world_spec
from walkctl.robot.model import SIDES, RobotModel, urdf_path
from walkctl.sim.base import FOOT_LINKS
from walkctl.sim.world import World

exp_path = sys.argv[1]
out = sys.argv[2]
overrides = sys.argv[3:]
exp = load_experiment(exp_path, overrides)
model = RobotModel(urdf_path(exp.robot.model))
q0 = model.standing_configuration()
world = World(world_spec(exp, model), model.joint_names)
world.reset(q0[7:], base_xy=(float(q0[0]), float(q0[1])))
ctrl = build_controller(model, exp.controller.to_params(), exp.world.friction, exp.world.timestep)
inner = getattr(ctrl, "inner", ctrl)
corners = {link: world._sole_corners_in_foot(link) for link in FOOT_LINKS}
side_link = {"left": "l_foot", "right": "r_foot"}
rows = []
n = int(round(exp.duration / world.dt))
obs = world.observe()
fell = None
for _ in range(n):
    o = ctrl.compute(obs)
    tau = world.step(o.torques)
    ratio = float(np.max(np.abs(tau) / world.effort_limit))
    obs = world.observe()
    forces = world.foot_contact_forces()
    step = inner._step
    r = dict(
        t=obs.time,
        qp=int(o.qp_failed),
        ratio=ratio,
        fl=forces["l_foot"],
        fr=forces["r_foot"],
        td=(o.touchdown[0] if o.touchdown else ""),
    )
    if step is not None:
        r["step"] = step.index
        r["stance"] = step.stance
        r["early"] = int(step.landed_early)
        r["tz"] = float(step.arc.target_in_world[2])
        r["tx"] = float(step.arc.target_in_world[0])
        r["ty"] = float(step.arc.target_in_world[1])
        r["nx"], r["ny"], r["nz"] = map(float, inner.ground.normal)
    # true per-foot geometry
    for s in SIDES:
        link = side_link[s]
        st = p.getLinkState(
            world.robot, world.link_index[link], computeForwardKinematics=True, physicsClientId=world.client
        )
        R = np.array(p.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        c = np.array(st[4]) + corners[link] @ R.T
        gaps = [ci[2] - world.ground_height(ci[0], ci[1]) for ci in c]
        ctr = c.mean(axis=0)
        r[s[0] + "x"], r[s[0] + "y"], r[s[0] + "z"] = map(float, ctr)
        r[s[0] + "g"] = float(ctr[2] - world.ground_height(ctr[0], ctr[1]))
        r[s[0] + "gmin"] = float(min(gaps))
        r[s[0] + "gmax"] = float(max(gaps))
        # true slope at foot centre
        h = 0.05
        dx = (world.ground_height(ctr[0] + h, ctr[1]) - world.ground_height(ctr[0] - h, ctr[1])) / (2 * h)
        dy = (world.ground_height(ctr[0], ctr[1] + h) - world.ground_height(ctr[0], ctr[1] - h)) / (2 * h)
        r[s[0] + "sx"], r[s[0] + "sy"] = dx, dy
        r[s[0] + "Rz"] = R[:, 2].tolist()
    bx, by, bz = obs.position_base_in_world
    r["bx"], r["by"], r["bz"] = float(bx), float(by), float(bz)
    r["tilt"] = math.degrees(math.acos(max(-1, min(1, world.link_z_axis_in_world_z("utorso")))))
    rows.append(r)
    reason = detect_fall(world, obs)
    if reason:
        fell = (obs.time, reason)
        break
world.close()
pickle.dump(dict(rows=rows, fell=fell), open(out, "wb"))
print("fell", fell, "ticks", len(rows))
