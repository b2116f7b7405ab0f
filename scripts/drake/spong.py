#!/usr/bin/env python3
"""Drake's AcrobotSpongController on the same starts as an `underactuated sweep` of the acrobot.

An independent check, run by hand (pip install drake); the project needs no Python.

    python3 scripts/drake/spong.py RUNS_CSV [--limit 20] [--t-end 60] [--window 0.05]

RUNS_CSV is the `runs.csv` of `underactuated sweep acrobot ... --out DIR`: its columns
`shoulder` and `shoulder_dot` (the passive angle from +x and its rate; the elbow starts at the
description's start unless the sweep moved it) give the starts. Drake measures theta1 from the
downward vertical, so theta1 = shoulder + pi/2, theta2 = elbow. Each start runs Drake's
AcrobotPlant (Spong's parameters, which acrobot.toml uses) under AcrobotSpongController
(energy shaping with partial feedback linearization, switching to LQR at x'Sx < 1000), its
torque saturated at --limit N m. A run counts as balanced when, from some time on until
--t-end, both angles stay within --window rad of the upright; the time printed is that time.
"""
import argparse
import csv
import math
import statistics
import sys

from pydrake.examples import AcrobotPlant, AcrobotSpongController
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Saturation, VectorLogSink


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def run(x0, limit, t_end, window):
    b = DiagramBuilder()
    plant = b.AddSystem(AcrobotPlant())
    ctrl = b.AddSystem(AcrobotSpongController())
    sat = b.AddSystem(Saturation([-limit], [limit]))
    log = b.AddSystem(VectorLogSink(4, publish_period=0.01))
    b.Connect(plant.get_output_port(0), ctrl.get_input_port(0))
    b.Connect(ctrl.get_output_port(0), sat.get_input_port(0))
    b.Connect(sat.get_output_port(0), plant.get_input_port(0))
    b.Connect(plant.get_output_port(0), log.get_input_port(0))
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    ctx.SetContinuousState(x0)
    sim.AdvanceTo(t_end)
    data = log.FindLog(ctx.get_root_context() if hasattr(ctx, "get_root_context") else ctx)
    t = data.sample_times()
    x = data.data()
    inside = [abs(wrap(x[0, k] - math.pi)) < window and abs(wrap(x[1, k])) < window for k in range(len(t))]
    if not inside[-1]:
        return None, count_entries(inside)
    k = len(t) - 1
    while k > 0 and inside[k - 1]:
        k -= 1
    return t[k], count_entries(inside)


def count_entries(inside):
    return sum(1 for a, b in zip(inside, inside[1:]) if b and not a)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("runs_csv")
    p.add_argument("--limit", type=float, default=20.0)
    p.add_argument("--t-end", type=float, default=60.0)
    p.add_argument("--window", type=float, default=0.05)
    a = p.parse_args()
    with open(a.runs_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    times, failed, reentries = [], 0, []
    for r in rows:
        sh = float(r["shoulder"])
        el = float(r.get("elbow", 0.0) or 0.0)
        shd = float(r.get("shoulder_dot", 0.0) or 0.0)
        eld = float(r.get("elbow_dot", 0.0) or 0.0)
        x0 = [sh + math.pi / 2, el, shd, eld]
        t, entries = run(x0, a.limit, a.t_end, a.window)
        reentries.append(entries)
        if t is None:
            failed += 1
        else:
            times.append(t)
    n = len(rows)
    print(f"Drake AcrobotSpongController, torque saturated at {a.limit} N m, {a.t_end} s, window {a.window} rad")
    print(f"balanced: {len(times)} of {n}")
    if times:
        times.sort()
        q90 = times[min(len(times) - 1, math.ceil(0.9 * len(times)) - 1)]
        print(f"time to stay within the window: median {statistics.median(times):.2f} s, 90% {q90:.2f} s, worst {times[-1]:.2f} s")
    print(f"runs that entered the window more than once: {sum(1 for e in reentries if e > 1)} of {n}")


if __name__ == "__main__":
    sys.exit(main())
