"""Figure: landing-height prediction error, late landings and torso tilt; before vs after."""

import pickle
import sys

import numpy as np

sys.path.insert(0, ".")
import matplotlib

matplotlib.use("Agg")
from collections import defaultdict

import matplotlib.pyplot as plt

from walkctl.config import load_experiment
from walkctl.experiment import world_spec
from walkctl.robot.model import RobotModel, urdf_path
from walkctl.sim.world import World

runs = [  # (label, pickle, seed)
    ("before (b6dcd31), seed 0", "/tmp/terr/base.pkl", 0),
    ("after, seed 0", "/tmp/terr/set.pkl", 0),
    ("before (b6dcd31), seed 1", "/tmp/terr/base_s1.pkl", 1),
    ("after, seed 1", "/tmp/terr/set_s1.pkl", 1),
]
model = RobotModel(urdf_path("atlas_v3"))
grounds = {}
fig, ax = plt.subplots(3, 2, figsize=(13, 9), sharex=True)
stats = []
for k, (label, path, seed) in enumerate(runs):
    try:
        d = pickle.load(open(path, "rb"))
    except FileNotFoundError:
        continue
    if seed not in grounds:
        exp = load_experiment("experiments/terrain.yaml", [f"world.terrain.seed={seed}"])
        grounds[seed] = World(world_spec(exp, model), model.joint_names).ground_height
    gh = grounds[seed]
    col = k % 2
    c = "tab:red" if "before" in label else "tab:green"
    by = defaultdict(list)
    for r in d["rows"]:
        if "step" in r:
            by[r["step"]].append(r)
    T, err, late_t, late_gap = [], [], [], []
    for i in sorted(by)[:-1]:
        last = by[i][-1]
        sw = "l" if last["stance"] == "right" else "r"
        T.append(last["t"])
        err.append(1000 * (last["tz"] + 0.005 - gh(last["tx"], last["ty"])))
        if not last["early"]:
            late_t.append(last["t"])
            late_gap.append(1000 * last[sw + "g"])
    err = np.array(err)
    stats.append((label, len(T), len(late_t), np.sqrt((err[3:] ** 2).mean()), err[3:].max(), d["fell"]))
    a = ax[0, seed]
    a.plot(T, err, ".-", color=c, label=label, lw=0.8)
    a = ax[1, seed]
    a.plot(late_t, late_gap, "o", color=c, label=f"{label}: {len(late_t)} of {len(T)} steps", ms=4)
    t = [r["t"] for r in d["rows"]][::20]
    tilt = [r["tilt"] for r in d["rows"]][::20]
    a = ax[2, seed]
    a.plot(t, tilt, color=c, label=label + (f": fell {d['fell'][0]:.1f} s" if d["fell"] else ": 60 s"), lw=0.8)
for seed in (0, 1):
    ax[0, seed].set_title(f"terrain.yaml (0.088 m), seed {seed}")
    ax[0, seed].set_ylabel("planned landing height\n- true ground at P[1] [mm]")
    ax[0, seed].axhline(0, color="k", lw=0.5)
    ax[1, seed].set_ylabel("late landings: sole centre\nabove ground at the switch [mm]")
    ax[1, seed].set_ylim(-1, 20)
    ax[2, seed].set_ylabel("torso tilt [deg]")
    ax[2, seed].set_ylim(0, 10)
    ax[2, seed].set_xlabel("time [s]")
    for r in range(3):
        ax[r, seed].legend(fontsize=7, loc="upper left")
fig.tight_layout()
fig.savefig(sys.argv[1], dpi=90)
for s in stats:
    label, steps, late, rms, worst, fell = s
    print(f"{label:<28s} steps {steps:3d} late {late:3d}  height err rms {rms:.1f} max {worst:.1f} mm  fell {fell}")
