#!/usr/bin/env python3
"""Writes dynamics-api/src/trig/table.rs: sin and cos of j pi/64, j = 0..128, each as an f64
head and an f64 tail, from a 400-bit evaluation (mpmath). Run from the repository root:
    python3 scripts/trig/table.py
"""
import mpmath

mpmath.mp.prec = 400
rows = []
for j in range(128):
    a = j * mpmath.pi / 64
    row = []
    for v in (mpmath.sin(a), mpmath.cos(a)):
        # The zeros of sin and cos at multiples of pi/2 are exact zeros, not 400-bit residues.
        if abs(v) < mpmath.mpf(10) ** -100:
            v = mpmath.mpf(0)
        head = float(v)
        row += [head, float(v - mpmath.mpf(head))]
    rows.append(row)
lines = [
    "//! The table of `sin a` and `cos a` at `a = j pi/64`, `j = 0..128`, for [`super::sin_cos`].",
    "",
    "/// `[sin a head, sin a tail, cos a head, cos a tail]` for `a = j pi/64`, `j = 0..128`; each",
    "/// head is `sin a` (or `cos a`) rounded to f64, the tail the rounded remainder (from a",
    "/// 400-bit evaluation with mpmath; the tests check the identities the table must satisfy).",
    "#[rustfmt::skip]",
    "#[allow(clippy::approx_constant, clippy::excessive_precision)]",
    "pub(super) static TABLE: [[f64; 4]; 128] = [",
]
lines += ["    [" + ", ".join(repr(x) for x in r) + "]," for r in rows]
lines.append("];")
with open("dynamics-api/src/trig/table.rs", "w") as f:
    f.write("\n".join(lines) + "\n")
