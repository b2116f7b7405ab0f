"""Speed of the Python package against Rust in the same process, as ratios (issue 29's goals).

    python python/bench/timing.py [--bin target/release/underactuated] [--repeat 7]
                                  [--system NAME ...]

Per system (by default the rotary pendulum, the tiptoebot and the acrobot):

1. ``System.terms`` over 10^6 random states against the four-state kernel ``terms_x4`` over
   the same states in Rust alone (``System._s._bench_terms(..., "kernel")``: the states
   packed four at a time before the clock starts, each result to ``black_box``, as
   ``casadi-race``'s ``ours_x4`` bench), and against what the binding runs in Rust
   (``"binding"``: the same arrays read, the nine output arrays written, allocated once).
   Best of ``--repeat`` rounds, the three sides interleaved in each round, in this thread's
   CPU time (``time.thread_time``, and the same clock in Rust: ``System.terms`` runs the
   kernel in the calling thread with the GIL released), steady under the machine's load.
2. One state: ``System.terms(q, qdot)`` with two numpy vectors, and the raw binding
   ``_terms``, per call (timeit), minus the one-state Rust call ``terms`` timed in Rust over
   the 10^6 states (``"one"``): the overhead of a call from Python. Thread CPU time too.
3. ``simulate`` from Python against the command line for the same run
   (``underactuated simulate SYSTEM --json ...``), whose start-up is subtracted: the same
   binary's ``--version`` (process start, loading, argument parsing, no system), timed in the
   same rounds. Wall time and CPU time (``process_time`` for Python; the child's user and
   system time from ``getrusage`` for the command line), best of ``--repeat`` rounds.

Prints one line per figure and the load (``os.getloadavg``) before and after. Build the
wheel in release (``pip install ./python``) and the binary with ``cargo build --release``.
"""

import argparse
import os
import pathlib
import resource
import subprocess
import time
import timeit

import numpy as np

import underactuated as ua

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The runs timed for goal 3: long enough that the command line's start-up is a small part,
# with the box switch (the basin's estimate would read and write the basin cache), and a
# short run where the start-up is most of the command line's time.
RUNS = {
    "rotary-pendulum": [
        dict(switch="box", torque_limit=0.3, from_rest=True, t_end=300),
        dict(switch="box", t_end=60),
    ],
    "tiptoebot": [dict(switch="box", rig="rate=1000 encoder=4096", t_end=300)],
    "acrobot": [dict(switch="box", rig="rate=1000 encoder=4096", t_end=300)],
}


def load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(f):
    """Wall and CPU seconds of ``f()`` (``f`` returns its CPU seconds, or None for this
    process's)."""
    c0, t0 = time.process_time(), time.perf_counter()
    cpu = f()
    t1, c1 = time.perf_counter(), time.process_time()
    return t1 - t0, (c1 - c0) if cpu is None else cpu


def run_cli(cmd):
    def f():
        c0 = child_cpu()
        subprocess.run(cmd, check=True, capture_output=True)
        return child_cpu() - c0

    return f


def terms_figures(s, repeat):
    name, w = s.name, s.n_active + 1
    n = 1_000_000
    rng = np.random.default_rng(1)
    q, qd = rng.uniform(-3, 3, (n, w)), rng.uniform(-2, 2, (n, w))
    kernel = binding = py = one = float("inf")
    for _ in range(repeat):
        kernel = min(kernel, s._s._bench_terms(q, qd, 2, "kernel"))
        binding = min(binding, s._s._bench_terms(q, qd, 2, "binding"))
        t0 = time.thread_time()
        s.terms(q, qd)
        py = min(py, time.thread_time() - t0)
        one = min(one, s._s._bench_terms(q, qd, 1, "one"))
    ns = 1e9 / n
    print(f"{name}: terms over 10^6 states: System.terms {py * ns:.1f} ns/state, "
          f"terms_x4 in Rust {kernel * ns:.1f} ns/state (ratio {py / kernel:.2f}), "
          f"the binding's Rust {binding * ns:.1f} ns/state (ratio {py / binding:.2f})")
    q1, qd1 = q[:1].copy(), qd[:1].copy()
    v, vd = q1[0].copy(), qd1[0].copy()
    k = 20_000
    clock = dict(number=k, repeat=repeat, timer=time.thread_time)
    raw = min(timeit.repeat(lambda: s._s._terms(q1, qd1), **clock)) / k
    public = min(timeit.repeat(lambda: s.terms(v, vd), **clock)) / k
    rust1 = one / n
    print(f"{name}: terms at one state: System.terms {public * 1e9:.0f} ns/call, "
          f"{(public - rust1) * 1e9:.0f} ns over the Rust call's {rust1 * 1e9:.0f} ns "
          f"(the raw binding {raw * 1e9:.0f} ns/call, {(raw - rust1) * 1e9:.0f} ns over)")


def simulate_figures(name, opts, binary, repeat):
    words = ua.words(**opts)
    cli = run_cli([binary, "simulate", name, "--json", *words])
    start = run_cli([binary, "--version"])
    py = lambda: (ua.simulate(name, **opts), None)[1]
    best = {k: [float("inf"), float("inf")] for k in ("cli", "start", "py")}
    for _ in range(repeat):
        for k, f in (("start", start), ("cli", cli), ("py", py)):
            wall, cpu = timed(f)
            best[k] = [min(best[k][0], wall), min(best[k][1], cpu)]
    (cw, cc), (sw, sc), (pw, pc) = best["cli"], best["start"], best["py"]
    print(f"{name}: simulate {' '.join(words)}: python {pw * 1e3:.1f} ms wall "
          f"{pc * 1e3:.1f} ms CPU; command line {cw * 1e3:.1f} ms wall {cc * 1e3:.1f} ms CPU "
          f"less its start-up {sw * 1e3:.1f} / {sc * 1e3:.1f} ms; ratio wall "
          f"{pw / (cw - sw):.3f}, CPU {pc / (cc - sc):.3f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "underactuated"))
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--system", action="append")
    a = ap.parse_args()
    print(f"load average before: {load()}")
    for name in a.system or list(RUNS):
        terms_figures(ua.System(name), a.repeat)
        for opts in RUNS.get(name, [dict(switch="box", t_end=60)]):
            simulate_figures(name, opts, a.bin, a.repeat)
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
