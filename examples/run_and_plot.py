"""Walk at a commanded speed, sample the CoM velocity from a stepped Session, plot it.

    python examples/run_and_plot.py [--seconds 20] [--v-ref 0.3] [--out runs/com_velocity.png]

Prints the run's summary (the dict of `walkctl run`) and writes the plot: CoM velocity x and
y against v_ref.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pinocchio as pin  # noqa: E402

import walkctl  # noqa: E402
from walkctl.robot.model import state_from_observation  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds")
    parser.add_argument("--v-ref", type=float, default=0.3, help="forward speed [m/s]")
    parser.add_argument("--out", type=Path, default=Path("runs/com_velocity.png"))
    args = parser.parse_args()

    exp = walkctl.load_experiment("walk", overrides=[f"controller.v_ref=[{args.v_ref},0]", f"duration={args.seconds}"])
    times, vx, vy = [], [], []
    with walkctl.Session(exp) as session:
        model = session.model.model
        data = model.createData()  # our own: the controller's model data stays the controller's
        while session.time < exp.duration - 1e-9 and session.step(10):  # 10 ms between samples
            q, v = state_from_observation(session.observation)
            pin.centerOfMass(model, data, q, v)
            times.append(session.time)
            vx.append(float(data.vcom[0][0]))
            vy.append(float(data.vcom[0][1]))
        summary = session.summary()

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(times, vx, label="CoM velocity x")
    ax.plot(times, vy, label="CoM velocity y")
    ax.axhline(args.v_ref, color="k", lw=0.8, ls="--", label="v_ref x")
    ax.set(xlabel="simulated time [s]", ylabel="[m/s]", title=f"walk at {args.v_ref} m/s")
    ax.legend(loc="lower right")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100)
    print(json.dumps(summary))
    print(f"wrote {args.out} ({len(times)} samples)")


if __name__ == "__main__":
    main()
