"""Speed of the Python package against Rust in the same process, as ratios (issue 29's goals).

    python python/bench/timing.py [--bin target/release/underactuated] [--repeat 5]

1. ``System.terms`` over 10^6 states against the same kernel, layout and buffers timed in Rust
   alone (``System._s._bench_terms``, no Python in the loop): best of ``--repeat`` each.
2. One state: ``System.terms`` and the raw binding per call (timeit), minus the Rust time per
   state of (1): the overhead of a call from Python.
3. ``simulate`` from Python against the command line for the same run: the binary's wall time
   minus its start-up (``underactuated systems``, which loads nothing), best of ``--repeat``.
Prints one line per figure. Build the wheel with the profile to be measured (release:
``pip install ./python``).
"""

import argparse
import pathlib
import subprocess
import time
import timeit

import numpy as np

import underactuated as ua

ROOT = pathlib.Path(__file__).resolve().parents[2]


def best(f, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return min(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "underactuated"))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--system", default="tiptoebot")
    a = ap.parse_args()
    s = ua.System(a.system)
    w = s.n_active + 1
    n = 1_000_000
    rng = np.random.default_rng(1)
    q, qd = rng.uniform(-3, 3, (n, w)), rng.uniform(-2, 2, (n, w))
    t_rust = s._s._bench_terms(q, qd, a.repeat)
    t_py = best(lambda: s.terms(q, qd), a.repeat)
    print(f"terms over 10^6 states ({a.system}): python {t_py * 1e9 / n:.1f} ns/state, "
          f"rust {t_rust * 1e9 / n:.1f} ns/state, ratio {t_py / t_rust:.3f}")
    q1, qd1 = q[:1].copy(), qd[:1].copy()
    k = 100_000
    raw = min(timeit.repeat(lambda: s._s._terms(q1, qd1), number=k, repeat=a.repeat)) / k
    public = min(timeit.repeat(lambda: s.terms(q1[0], qd1[0]), number=k // 10, repeat=a.repeat)) / (k // 10)
    per_state = t_rust / n
    print(f"terms at one state: binding {raw * 1e9:.0f} ns/call ({(raw - per_state) * 1e9:.0f} ns over "
          f"the Rust kernel's {per_state * 1e9:.0f} ns), System.terms {public * 1e9:.0f} ns/call")
    opts = dict(switch="box", t_end=60)
    words = ua.words(**opts)
    cli = lambda: subprocess.run([a.bin, "simulate", "rotary-pendulum", "--json", *words],
                                 check=True, capture_output=True)
    start = lambda: subprocess.run([a.bin, "systems"], check=True, capture_output=True)
    t_cli = best(cli, a.repeat) - best(start, a.repeat)
    t_sim = best(lambda: ua.simulate("rotary-pendulum", **opts), a.repeat)
    print(f"simulate rotary-pendulum {' '.join(words)}: python {t_sim * 1e3:.1f} ms, "
          f"command line {t_cli * 1e3:.1f} ms (start-up subtracted), ratio {t_sim / t_cli:.3f}")


if __name__ == "__main__":
    main()
