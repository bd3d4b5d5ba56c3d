"""Fingerprint of closed-loop runs, to check that a performance change leaves the results
bitwise unchanged.

    python benchmarks/identity.py OUT.json [--seconds 6] [--only walk stand ...] [--set PATH=VALUE ...]
    python benchmarks/identity.py --compare A.json B.json

For each scenario it runs a ``walkctl.session.Session`` as ``walkctl run`` does, with the controller's
commanded torques of every tick hashed (SHA-256 of their bytes, in tick order) and, with
recording on, every TickSample the recorder receives (all fields but the wall-clock timings).
The summary is kept without its wall-clock fields. Two fingerprints are equal only if every
tick's torques are bitwise equal. It imports the walkctl of the tree it is in (not an
installed one), so it can fingerprint a worktree.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this tree's walkctl, even where another is installed
WALL_CLOCK_FIELDS = ("wall_time", "real_time_factor", "tick_ms", "mpc_ms", "wbc_ms", "recording")

SCENARIOS = {
    "walk": ("walk.yaml", []),
    "walk_recorded": ("walk.yaml", []),
    "stand": ("stand.yaml", []),
    # sensor and torque noise and a push while walking (with the delay too it falls at 0.5 s)
    "perturbed": (
        "walk.yaml",
        [
            "perturbations.noise.position_deg=0.5",
            "perturbations.noise.velocity_deg_s=2.0",
            "perturbations.noise.torque_nm=1.0",
            "perturbations.pushes=[{start: 3.0, duration: 0.3, force: [0.0, 30.0, 0.0], link: pelvis}]",
        ],
    ),
    "delayed": ("walk.yaml", ["perturbations.delay=0.003"]),
    "turning": ("walk.yaml", ["controller.v_ref=[0.3,0]", "controller.yaw_rate=0.3"]),  # the turning MPC
}


class _Hasher:
    def __init__(self) -> None:
        self.torques = hashlib.sha256()
        self.samples = hashlib.sha256()
        self.ticks = 0
        self.n_samples = 0


def _update_array(h, value) -> None:
    if value is None:
        h.update(b"None")
    elif isinstance(value, tuple):
        for item in value:
            _update_array(h, item)
    else:
        a = np.ascontiguousarray(np.asarray(value, dtype=float))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())


def run(name: str, seconds: float, extra: list[str] | None = None) -> dict:
    import walkctl
    from walkctl.config import load_experiment
    from walkctl.session import Session

    hasher = _Hasher()

    class HashingController:
        def __init__(self, inner) -> None:
            self.inner = inner

        def compute(self, obs):
            out = self.inner.compute(obs)
            hasher.torques.update(np.ascontiguousarray(out.torques, dtype=float).tobytes())
            hasher.ticks += 1
            return out

    def hash_sample(sample) -> None:
        h = hasher.samples
        h.update(repr(sample.time).encode())
        for field in (
            "link_positions_in_world",
            "link_quaternions_xyzw_in_world",
            "com_position_in_world",
            "com_velocity_in_world",
            "v_ref",
            "leg_torques",
            "planned_footsteps_in_world",
            "swing_arc_in_world",
            "push",
        ):
            _update_array(h, getattr(sample, field))
        hasher.n_samples += 1

    experiment, overrides = SCENARIOS[name]
    exp = load_experiment(ROOT / "experiments" / experiment, [*overrides, *(extra or []), f"duration={seconds}"])
    recording = Path(tempfile.mkdtemp()) / "identity.rrd" if name == "walk_recorded" else None
    # walkctl run's construction path, with the two hooks that see every tick's torques and samples
    with Session(exp, recording=recording, wrap_controller=HashingController, on_sample=hash_sample) as session:
        session.run()
        summary = session.summary()
    return {
        "walkctl": str(Path(walkctl.__file__).parent),
        "ticks": hasher.ticks,
        "torques_sha256": hasher.torques.hexdigest(),
        "samples": hasher.n_samples,
        "samples_sha256": hasher.samples.hexdigest() if hasher.n_samples else None,
        "summary": {k: v for k, v in summary.items() if k not in WALL_CLOCK_FIELDS},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", type=Path)
    parser.add_argument("--seconds", type=float, default=6.0)
    parser.add_argument("--only", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"))
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="on every scenario")
    args = parser.parse_args()
    if args.compare:
        a, b = (json.loads(p.read_text()) for p in args.compare)
        same = True
        for name in sorted(set(a) | set(b)):
            if name not in a or name not in b:
                print(f"{name:14s} only in {'A' if name in a else 'B'}")
                continue
            ra = {k: v for k, v in a.get(name, {}).items() if k != "walkctl"}
            rb = {k: v for k, v in b.get(name, {}).items() if k != "walkctl"}
            # a summary field one side does not have yet (a newer walkctl's) is no difference
            # in the run: it is named, and the shared fields are compared
            sa, sb = ra.pop("summary", {}), rb.pop("summary", {})
            added = sorted(set(sa) ^ set(sb))
            ra["summary"] = {k: v for k, v in sa.items() if k in sb}
            rb["summary"] = {k: v for k, v in sb.items() if k in sa}
            ok = ra == rb
            same &= ok
            note = f" (summary fields in one only: {', '.join(added)})" if added else ""
            print(f"{name:14s} {'identical' if ok else 'DIFFERENT'}{note}")
            if not ok:
                for k in sorted(set(ra) | set(rb)):
                    if ra.get(k) != rb.get(k):
                        print(f"  {k}: {ra.get(k)} != {rb.get(k)}")
        raise SystemExit(0 if same else 1)
    result = {name: run(name, args.seconds, args.set) for name in args.only}
    for name, r in result.items():
        print(
            f"{name:14s} ticks {r['ticks']} torques {r['torques_sha256'][:16]} samples {r['samples']}"
            f" {(r['samples_sha256'] or '')[:16]} fell {r['summary']['fell']} ({r['walkctl']})"
        )
    if args.out:
        args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
