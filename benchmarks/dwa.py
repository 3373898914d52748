"""Median compute time of one ``dynamic_window`` control step, with ≈ 1,000-point obstacle clouds.

    .venv/bin/python benchmarks/dwa.py [--json] [--steps N]

Cases (only ``controller.step()`` is timed: CPU time of this process around each call, in ms, so that other
processes on the machine count less):

- ``lidar_room``: the Summit XL follows the a = 4.22 m lemniscate at 1 m/s in closed loop in the built-in
  simulator, inside a walled room with four pillars 1–1.3 m from the path, seen by a 360° lidar with
  1,000 beams (0.36°) and 10 m range: every beam hits, so the cloud has ≈ 1,000 points.
- ``dense``: the worst case, 1,000 points drawn uniformly in the annulus 0.9–4 m around the robot every
  cycle (≈ 40 % of them within the rollouts' reach), robot at 0.9 m/s on a straight path.
- ``empty``: no cloud (the rollouts and the objective alone).
- ``lidar_room_icr``: ``lidar_room`` with the avoidance benchmark's settings (commands through the ICR
  model, with its side slip in the rollouts; ``max_ang_vel`` 1 rad/s).

Reported: median and 90th percentile per case, the number of (v, ω) rollouts and of predicted points per
rollout, the mean cloud size. Target: ≤ 2 ms per step with ≥ 300 rollouts and ~1,000 points.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from gerona.control import make_controller
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import straight
from gerona.robots import get_preset
from gerona.sim.build import build
from gerona.sim.scenario import parse_scenario

ROOM = [
    {"type": "box", "x": 0.0, "y": 3.2, "length": 13.0, "width": 0.2},
    {"type": "box", "x": 0.0, "y": -3.2, "length": 13.0, "width": 0.2},
    {"type": "box", "x": 6.6, "y": 0.0, "length": 0.2, "width": 6.6},
    {"type": "box", "x": -6.6, "y": 0.0, "length": 0.2, "width": 6.6},
    {"type": "circle", "x": 2.8, "y": 0.0, "radius": 0.2},
    {"type": "circle", "x": -2.8, "y": 0.0, "radius": 0.2},
    {"type": "circle", "x": 0.0, "y": 1.4, "radius": 0.2},
    {"type": "circle", "x": 0.0, "y": -1.4, "radius": 0.2},
]


def _summary(times: list[float]) -> dict[str, float]:
    ms = np.asarray(times) * 1e3
    return {"median_ms": float(statistics.median(ms)), "p90_ms": float(np.percentile(ms, 90))}


def lidar_room(steps: int, params: dict[str, object] | None = None) -> dict[str, float]:
    data = {
        "name": "bench_dwa_room",
        "robot": {"preset": "summit_xl"},
        "terrain": {"name": "vinyl", "roughness": 0.02},
        "path": {"generator": "lemniscate", "params": {"a": 4.22, "laps": 5}},
        "controller": {"name": "dynamic_window", "params": params or {}},
        "speed": 1.0,
        "obstacles": ROOM,
        "sensors": {"lidar": {"range_max_m": 10.0, "resolution_deg": 0.36, "rate_hz": 50.0}},
        "sim": {"duration_s": steps * 0.02 + 1.0},
    }
    setup = build(parse_scenario(data))
    sim, ctrl = setup.simulator, setup.controller
    obs = sim.reset(pose=setup.start)
    ctrl.set_path(setup.path)
    times, sizes = [], []
    clock = time.process_time
    for _ in range(steps):
        t0 = clock()
        out = ctrl.step(obs, 0.02)
        times.append(clock() - t0)
        sizes.append(len(obs.obstacles))
        if ctrl.done or sim.collided:
            break
        obs = sim.step(out.command)
    return {**_summary(times), "cloud_points_mean": float(np.mean(sizes)), "steps": len(times)}


def synthetic(steps: int, dense: bool) -> dict[str, float]:
    ctrl = make_controller("dynamic_window", get_preset("summit_xl"))
    ctrl.set_path(straight(length_m=1000.0))
    ctrl.set_desired_speed(1.0)
    rng = np.random.default_rng(0)
    times = []
    clock = time.process_time
    for k in range(steps):
        if dense:
            ang, r = rng.uniform(-np.pi, np.pi, 1000), rng.uniform(0.9, 4.0, 1000)
            cloud = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
        else:
            cloud = np.zeros((0, 2))
        obs = Observation(
            0.02 * k, Pose2D(1.0 + 0.01 * k, 0.1, 0.05), Twist2D(0.9, 0.0, 0.1), obstacles=cloud
        )
        ctrl._v_cmd, ctrl._w_cmd = 0.9, 0.1  # the same window every cycle
        t0 = clock()
        ctrl.step(obs, 0.02)
        times.append(clock() - t0)
    return {**_summary(times), "cloud_points_mean": 1000.0 if dense else 0.0, "steps": steps}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print exactly one JSON object")
    ap.add_argument("--steps", type=int, default=1500, help="control steps per case")
    args = ap.parse_args()
    probe = make_controller("dynamic_window", get_preset("summit_xl"))
    out = {
        "rollouts": probe.num_rollouts,
        "points_per_rollout": len(probe._u_ell),
        "cases": {
            "lidar_room": lidar_room(args.steps),
            "lidar_room_icr": lidar_room(args.steps, {"velocity_from_icr": True, "max_ang_vel": 1.0}),
            "dense": synthetic(max(50, args.steps // 5), True),
            "empty": synthetic(max(50, args.steps // 5), False),
        },
        "target_ms": 2.0,
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"dynamic_window: {out['rollouts']} (v, ω) rollouts × {out['points_per_rollout']} predicted points")
    for name, d in out["cases"].items():
        print(
            f"  {name:<11} median {d['median_ms']:6.3f} ms   p90 {d['p90_ms']:6.3f} ms   "
            f"cloud {d['cloud_points_mean']:6.0f} points   ({d['steps']} steps)"
        )
    print("  target: ≤ 2 ms per step")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
