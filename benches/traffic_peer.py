"""The traffic-simulation peers of `cargo bench --bench world`: SUMO (through libsumo) on the same
Town05, converted from maps/Town05.xodr by SUMO's netconvert, and highway-env when it is installed.

For each vehicle count it keeps that many vehicles on the network (every vehicle that arrives is
replaced by a new one on a random route), steps 0.1 s at a time — the tick of glad's world — for
the given simulated seconds after a warm-up, and prints one JSON object:

    {"sumo": [{"vehicles": N, "mean_on_network": ..., "steps_per_s": ..., "vehicle_updates_per_s": ...,
               "real_time_factor": ..., "collisions": ..., "teleports": ...}, ...],
     "highway_env": [...] or a string saying why it was not measured}

Install the peers with `scripts/setup.sh --traffic-peers` (PyPI's eclipse-sumo, libsumo, highway-env).

Run: .venv/bin/python benches/traffic_peer.py --map maps/Town05.xodr --vehicles 20 60 120 240
"""

import argparse
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

CHECK_JUNCTIONS = os.environ.get("SUMO_CHECK_JUNCTIONS", "true")


def sumo_network(xodr: str, workdir: str) -> str:
    """Town05 as a SUMO network (netconvert's OpenDRIVE import), written under `workdir`."""
    netconvert = shutil.which("netconvert") or os.path.join(os.path.dirname(sys.executable), "netconvert")
    net = os.path.join(workdir, "town.net.xml")
    subprocess.run(
        [netconvert, "--opendrive-files", xodr, "-o", net, "--no-warnings", "true"],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return net


def bench_sumo(net: str, vehicles: int, seconds: float, warmup_s: float, seed: int) -> dict:
    import libsumo as traci

    rng = random.Random(seed)
    traci.start(
        [
            "sumo",
            "-n", net,
            "--step-length", "0.1",
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--collision.action", "warn",
            "--collision.check-junctions", CHECK_JUNCTIONS,
            "--seed", str(seed),
        ]
    )
    edges = [e for e in traci.edge.getIDList() if not e.startswith(":")]
    routes = 0

    def add_vehicle():
        # A random drivable route: random edge pairs until SUMO finds a path between them.
        nonlocal routes
        for _ in range(50):
            a, b = rng.choice(edges), rng.choice(edges)
            if a == b:
                continue
            r = traci.simulation.findRoute(a, b)
            if r.edges and len(r.edges) > 1:
                rid = f"r{routes}"
                traci.route.add(rid, r.edges)
                traci.vehicle.add(f"v{routes}", rid, departLane="best", departSpeed="max")
                routes += 1
                return

    for _ in range(vehicles):
        add_vehicle()

    def run(seconds: float) -> dict:
        steps = int(round(seconds / 0.1))
        updates = collisions = teleports = 0
        start = time.perf_counter()
        for _ in range(steps):
            traci.simulationStep()
            on = traci.vehicle.getIDCount()
            updates += on
            collisions += traci.simulation.getCollidingVehiclesNumber()
            teleports += traci.simulation.getStartingTeleportNumber()
            # Keep the count: replace the arrived (running + waiting to depart = `vehicles`).
            for _ in range(vehicles - traci.simulation.getMinExpectedNumber()):
                add_vehicle()
        wall = time.perf_counter() - start
        return {
            "steps": steps,
            "wall_s": wall,
            "updates": updates,
            "collisions": collisions,
            "teleports": teleports,
        }

    run(warmup_s)
    r = run(seconds)
    traci.close()
    return {
        "vehicles": vehicles,
        "mean_on_network": r["updates"] / r["steps"],
        "steps_per_s": r["steps"] / r["wall_s"],
        "vehicle_updates_per_s": r["updates"] / r["wall_s"],
        "real_time_factor": r["steps"] * 0.1 / r["wall_s"],
        "collisions": r["collisions"],
        "teleports": r["teleports"],
    }


def bench_highway_env(vehicles: int, seconds: float, seed: int) -> dict:
    import gymnasium as gym
    import highway_env  # noqa: F401  (registers the environments)

    env = gym.make(
        "highway-fast-v0",
        config={
            "vehicles_count": vehicles,
            "lanes_count": 4,
            "simulation_frequency": 10,
            "policy_frequency": 10,
            "duration": 10**9,
            "offscreen_rendering": True,
        },
    )
    env.reset(seed=seed)
    steps = int(round(seconds / 0.1))
    crashes = 0
    start = time.perf_counter()
    on = 0
    for _ in range(steps):
        _, _, terminated, _, _ = env.step(1)  # IDLE: the ego keeps its lane
        on += len(env.unwrapped.road.vehicles)
        crashes += sum(v.crashed for v in env.unwrapped.road.vehicles)
        if terminated:
            env.reset(seed=seed)
    wall = time.perf_counter() - start
    env.close()
    return {
        "vehicles": vehicles,
        "mean_on_network": on / steps,
        "steps_per_s": steps / wall,
        "vehicle_updates_per_s": on / wall,
        "real_time_factor": steps * 0.1 / wall,
        "collisions": crashes,
        "teleports": 0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", required=True)
    ap.add_argument("--vehicles", type=int, nargs="+", default=[20, 60, 120, 240])
    ap.add_argument("--seconds", type=float, default=100.0, help="simulated seconds timed")
    ap.add_argument("--warmup", type=float, default=5.0, help="simulated seconds before timing")
    ap.add_argument("--highway-seconds", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=5)
    args = ap.parse_args()
    out: dict = {}
    with tempfile.TemporaryDirectory() as work:
        try:
            net = sumo_network(args.map, work)
            out["sumo"] = [bench_sumo(net, n, args.seconds, args.warmup, args.seed) for n in args.vehicles]
        except ImportError as e:
            out["sumo"] = f"not installed ({e}); scripts/setup.sh --traffic-peers"
    try:
        out["highway_env"] = [bench_highway_env(n, args.highway_seconds, args.seed) for n in args.vehicles]
    except ImportError as e:
        out["highway_env"] = f"not installed ({e}); scripts/setup.sh --traffic-peers"
    json.dump(out, sys.stdout)
    print()


if __name__ == "__main__":
    main()
