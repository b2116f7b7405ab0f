#!/usr/bin/env python3
"""Re-runs the commands behind the figures of docs/results/*.md and checks or rewrites them.

A figure is marked by an HTML comment (not rendered) on the line or lines before the block
(table, paragraph or fenced block) that prints it:

    <!-- results: cmd="simulate rotary-pendulum --json" fig="caught at {t_switch:.2f} s" -->

- `cmd`: the command, as on the page, without the leading `underactuated` (the script runs
  the release binary, `--bin` to choose another). Quote words inside it with single quotes
  (`--gains 'kp=0.02'`). The word `OUT` is replaced by a fresh temporary folder.
- `fig`: the text as printed, with each figure a placeholder `{path}` or `{path:spec}`:
  `path` picks from the command's JSON output (`basin.rho`, `peak_torque.0`,
  `max(peak_torque)`, `min(...)`, `len(...)`), `spec` is Python's format specification
  (`.2f`, `,.2f`, `.4g`); `{*}` matches a figure another marker checks (to make the template
  unique on its line). The rest of the text is literal and must occur as written. The
  template must match exactly one line of the block, exactly once.
- `file` (optional): read the JSON from this file of `OUT` instead of the standard output
  (`file="summary.json"`); `csv` (optional): pick from a CSV file of `OUT` instead: paths are
  then `max(COLUMN)`, `min(COLUMN)`, `len(COLUMN)`, `median(COLUMN)`, `nth(COLUMN,K)` (the
  K-th smallest, 1-based) over the rows that pass `where="COLUMN=VALUE"`.
- `class` (optional): `cheap` (the default: seconds; `--check` runs them, and CI), `long`
  (deterministic, but minutes: only with `--slow`) or `wall` (a wall time, not deterministic:
  re-run only by `--write --slow`, never checked).

Every command of one run of the script shares one fresh basin cache (`UNDERACTUATED_CACHE` in
a temporary folder), so no basin comes from an older build's cache.

    python3 scripts/results/results.py --check            # exit 1 when a printed figure moved
    python3 scripts/results/results.py --write [--slow]   # rewrite the pages' figures
    python3 scripts/results/results.py --list             # the markers, their commands

Python 3.11, standard library only: CI has it, and the job is text (find the marks, run a
command, format a number, compare a string) that needs no build of its own.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGES = ROOT / "docs" / "results"
CLASSES = ("cheap", "long", "wall")
# One placeholder: {path} or {path:spec}; a path may hold a call's parentheses and comma.
PLACEHOLDER = re.compile(r"\{([^{}:]+)(?::([^{}]*))?\}")
# What a figure may look like on the page: a number (signs, thousands separators, exponent)
# or a word ("holds", "-", "none").
FIGURE = r"([-+]?[0-9][0-9,]*(?:\.[0-9]*)?(?:[eE][-+]?[0-9]+)?|[A-Za-z-]+)"
MARK_START = "<!-- results:"
ATTR = re.compile(r'\s*([a-z]+)="([^"]*)"')
TIMEOUT = 1800


class MarkError(Exception):
    """A marker the script cannot use: says where and why."""


@dataclass
class Mark:
    page: Path
    line: int  # 1-based line of the marker
    cmd: str
    fig: str
    cls: str = "cheap"
    file: str | None = None
    csv: str | None = None
    where: str | None = None
    # The block the marker applies to: 0-based line indices into the page.
    block: list[int] = field(default_factory=list)

    @property
    def at(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"

    def key(self) -> tuple:
        return (self.cmd, self.file, self.csv)


def parse_attrs(text: str, at: str) -> dict[str, str]:
    attrs: dict[str, str] = {}
    pos = 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = ATTR.match(text, pos)
        if not m:
            raise MarkError(f"{at}: cannot read the marker from `{text[pos:].strip()}`")
        if m.group(1) in attrs:
            raise MarkError(f"{at}: `{m.group(1)}` is given twice")
        attrs[m.group(1)] = m.group(2)
        pos = m.end()
    return attrs


def block_after(lines: list[str], i: int) -> list[int]:
    """The 0-based lines of the block starting at line `i` (blank lines before it skipped):
    a fenced block to its closing fence, else the lines up to the next blank line."""
    while i < len(lines) and lines[i].strip() == "":
        i += 1
    if i >= len(lines):
        return []
    s = lines[i].lstrip()
    fence = re.match(r"(`{3,}|~{3,})", s)
    if fence:
        f = fence.group(1)
        out = [i]
        j = i + 1
        while j < len(lines):
            out.append(j)
            t = lines[j].strip()
            if t.startswith(f[0] * len(f)) and set(t) == {f[0]}:
                break
            j += 1
        return out
    out = []
    while i < len(lines) and lines[i].strip() != "":
        out.append(i)
        i += 1
    return out


def marks_of(page: Path) -> list[Mark]:
    lines = page.read_text(encoding="utf-8").split("\n")
    marks: list[Mark] = []
    pending: list[Mark] = []
    i = 0
    in_fence = None
    while i < len(lines):
        stripped = lines[i].strip()
        fence = re.match(r"(`{3,}|~{3,})", stripped)
        if in_fence is None and fence:
            in_fence = fence.group(1)[0]
        elif in_fence is not None and stripped and set(stripped) == {in_fence}:
            in_fence = None
        if in_fence is None and stripped.startswith(MARK_START):
            start = i
            text = stripped
            while "-->" not in text:
                i += 1
                if i >= len(lines):
                    raise MarkError(f"{page.relative_to(ROOT)}:{start + 1}: marker not closed by -->")
                text += " " + lines[i].strip()
            body = text[len(MARK_START) : text.index("-->")]
            at = f"{page.relative_to(ROOT)}:{start + 1}"
            attrs = parse_attrs(body, at)
            for k in attrs:
                if k not in ("cmd", "fig", "class", "file", "csv", "where"):
                    raise MarkError(f"{at}: unknown attribute `{k}`")
            if "cmd" not in attrs or "fig" not in attrs:
                raise MarkError(f"{at}: a marker needs cmd=\"...\" and fig=\"...\"")
            cls = attrs.get("class", "cheap")
            if cls not in CLASSES:
                raise MarkError(f"{at}: class `{cls}` is not one of {', '.join(CLASSES)}")
            if not PLACEHOLDER.search(attrs["fig"]):
                raise MarkError(f"{at}: fig has no {{placeholder}}")
            pending.append(
                Mark(page, start + 1, attrs["cmd"], attrs["fig"], cls, attrs.get("file"),
                     attrs.get("csv"), attrs.get("where"))
            )
            i += 1
            continue
        if pending and stripped != "":
            block = block_after(lines, i)
            for m in pending:
                m.block = block
            marks.extend(pending)
            pending = []
        i += 1
    if pending:
        raise MarkError(f"{pending[0].at}: marker with no block after it")
    return marks


def template_regex(fig: str) -> tuple[re.Pattern, list[tuple[str, str]]]:
    parts, holes, pos = [], [], 0
    for m in PLACEHOLDER.finditer(fig):
        parts.append(re.escape(fig[pos : m.start()]))
        parts.append(FIGURE)
        holes.append((m.group(1).strip(), m.group(2) or ""))
        pos = m.end()
    parts.append(re.escape(fig[pos:]))
    return re.compile("".join(parts)), holes


def locate(mark: Mark, lines: list[str]) -> tuple[int, re.Match]:
    """The one line of the mark's block and the one match of its template there."""
    rx, _ = template_regex(mark.fig)
    hits = [(j, m) for j in mark.block for m in rx.finditer(lines[j])]
    if len(hits) != 1:
        where = ", ".join(str(j + 1) for j, _ in hits) or "none"
        raise MarkError(
            f"{mark.at}: fig `{mark.fig}` matches {len(hits)} times in its block (lines {where}); it must match once"
        )
    return hits[0]


def pick_json(data, path: str, at: str):
    call = re.fullmatch(r"(max|min|len|sum)\((.+)\)", path)
    if call:
        v = pick_json(data, call.group(2), at)
        if not isinstance(v, list):
            raise MarkError(f"{at}: `{call.group(2)}` is not a list")
        return {"max": max, "min": min, "len": len, "sum": sum}[call.group(1)](v)
    v = data
    for part in path.split("."):
        if isinstance(v, list) and part.isdigit() and int(part) < len(v):
            v = v[int(part)]
        elif isinstance(v, dict) and part in v:
            v = v[part]
        else:
            raise MarkError(f"{at}: the output has no `{path}` (at `{part}`)")
    return v


def pick_csv(rows: list[dict], path: str, where: str | None, at: str):
    if where:
        col, _, val = where.partition("=")
        rows = [r for r in rows if r.get(col) == val]
    m = re.fullmatch(r"(max|min|len|median|nth)\(([^,()]+)(?:,(\d+))?\)", path)
    if not m:
        raise MarkError(f"{at}: csv path `{path}` is not max/min/len/median/nth(COLUMN)")
    fn, col = m.group(1), m.group(2).strip()
    if fn == "len":
        return len(rows)
    try:
        xs = sorted(float(r[col]) for r in rows)
    except (KeyError, ValueError) as e:
        raise MarkError(f"{at}: column `{col}`: {e}") from None
    if not xs:
        raise MarkError(f"{at}: no rows for `{path}`")
    if fn == "max":
        return xs[-1]
    if fn == "min":
        return xs[0]
    if fn == "median":
        return statistics.median(xs)
    k = int(m.group(3) or 0)
    if not 1 <= k <= len(xs):
        raise MarkError(f"{at}: nth({col},{k}) of {len(xs)} rows")
    return xs[k - 1]


def render(value, spec: str, at: str) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    try:
        return format(value, spec)
    except (ValueError, TypeError) as e:
        raise MarkError(f"{at}: cannot format {value!r} with `{spec}`: {e}") from None


class Runner:
    """Runs each distinct command once, with a shared fresh basin cache."""

    def __init__(self, binary: Path, verbose: bool):
        self.binary = binary
        self.verbose = verbose
        self.tmp = tempfile.TemporaryDirectory(prefix="results-")
        self.done: dict[str, tuple[str, Path, float]] = {}
        self.env = dict(os.environ, UNDERACTUATED_CACHE=str(Path(self.tmp.name) / "basin-cache"))

    def run(self, mark: Mark) -> tuple[str, Path, float]:
        if mark.cmd in self.done:
            return self.done[mark.cmd]
        out = Path(tempfile.mkdtemp(dir=self.tmp.name, prefix="out-"))
        words = [str(out) if w == "OUT" else w for w in shlex.split(mark.cmd)]
        if words and words[0] == "underactuated":
            words = words[1:]
        t0 = time.monotonic()
        try:
            p = subprocess.run([str(self.binary), *words], cwd=ROOT, env=self.env,
                               capture_output=True, text=True, timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            raise MarkError(f"{mark.at}: `{mark.cmd}` did not end within {TIMEOUT} s") from None
        dt = time.monotonic() - t0
        if self.verbose:
            print(f"  {dt:7.1f} s  {mark.cmd}", file=sys.stderr)
        if p.returncode != 0 and not (p.stdout.strip() or any(out.iterdir())):
            raise MarkError(f"{mark.at}: `{mark.cmd}` exited {p.returncode}: {p.stderr.strip()[-2000:]}")
        self.done[mark.cmd] = (p.stdout, out, dt)
        return self.done[mark.cmd]

    def figures(self, mark: Mark, old: list[str]) -> list[str]:
        """The figures as the command prints them now; a `{*}` keeps the page's."""
        new = self.computed(mark, [p for p, _ in template_regex(mark.fig)[1] if p != "*"])
        it = iter(new)
        return [o if p == "*" else next(it) for o, (p, _) in zip(old, template_regex(mark.fig)[1])]

    def computed(self, mark: Mark, _paths: list[str]) -> list[str]:
        stdout, out, _ = self.run(mark)
        holes = [(p, s) for p, s in template_regex(mark.fig)[1] if p != "*"]
        if mark.csv:
            try:
                with open(out / mark.csv, newline="", encoding="utf-8") as f:
                    rows = list(csv.DictReader(f))
            except OSError as e:
                raise MarkError(f"{mark.at}: {mark.csv}: {e}") from None
            return [render(pick_csv(rows, p, mark.where, mark.at), s, mark.at) for p, s in holes]
        text = stdout
        if mark.file:
            try:
                text = (out / mark.file).read_text(encoding="utf-8")
            except OSError as e:
                raise MarkError(f"{mark.at}: {mark.file}: {e}") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise MarkError(f"{mark.at}: `{mark.cmd}` did not print JSON ({e})") from None
        return [render(pick_json(data, p, mark.at), s, mark.at) for p, s in holes]


def selected(mark: Mark, mode: str, slow: bool) -> bool:
    if mark.cls == "cheap":
        return True
    if mark.cls == "long":
        return slow
    return slow and mode == "write"  # wall times are re-measured, never checked


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--check", action="store_true", help="exit 1 when a printed figure moved")
    g.add_argument("--write", action="store_true", help="rewrite the moved figures in place")
    g.add_argument("--list", action="store_true", help="list the markers")
    ap.add_argument("--slow", action="store_true",
                    help="also the `long` markers (and, with --write, the `wall` ones)")
    ap.add_argument("--bin", type=Path, default=ROOT / "target" / "release" / "underactuated",
                    help="the binary that runs the commands (default: the release build)")
    ap.add_argument("--verbose", "-v", action="store_true", help="print each command's time")
    ap.add_argument("pages", nargs="*", type=Path, help="pages (default: docs/results/*.md)")
    a = ap.parse_args(argv)
    pages = [p.resolve() for p in a.pages] or sorted(PAGES.glob("*.md"))
    mode = "check" if a.check else "write" if a.write else "list"
    try:
        marks = [m for p in pages for m in marks_of(p)]
    except MarkError as e:
        print(f"results: {e}", file=sys.stderr)
        return 2
    if mode == "list":
        for m in marks:
            print(f"{m.at}  [{m.cls}]  {m.cmd}  ->  {m.fig}")
        return 0
    if not a.bin.is_file():
        print(f"results: no binary at {a.bin} (cargo build --release, or --bin)", file=sys.stderr)
        return 2
    runner = Runner(a.bin, a.verbose)
    moved, errors, checked, skipped = 0, 0, 0, 0
    texts = {p: p.read_text(encoding="utf-8").split("\n") for p in pages}
    t0 = time.monotonic()
    for m in marks:
        if not selected(m, mode, a.slow):
            skipped += 1
            continue
        lines = texts[m.page]
        try:
            j, hit = locate(m, lines)
            new = runner.figures(m, list(hit.groups()))
        except MarkError as e:
            print(f"results: {e}", file=sys.stderr)
            errors += 1
            continue
        checked += 1
        old = list(hit.groups())
        if old == new:
            continue
        moved += 1
        rel = m.page.relative_to(ROOT)
        pairs = "; ".join(f"{o} -> {n}" for o, n in zip(old, new) if o != n)
        print(f"{rel}:{j + 1}: moved: {pairs}  (marker line {m.line}: {m.cmd})")
        if mode == "write":
            # Replace the figures inside the one match, right to left so the offsets hold.
            line = lines[j]
            for k in range(len(new) - 1, -1, -1):
                s, e = hit.span(k + 1)
                line = line[:s] + new[k] + line[e:]
            lines[j] = line
    if mode == "write":
        for p, lines in texts.items():
            text = "\n".join(lines)
            if text != p.read_text(encoding="utf-8"):
                p.write_text(text, encoding="utf-8")
    print(
        f"results: {checked} figure markers {'checked' if mode == 'check' else 'run'}, {moved} moved, "
        f"{errors} errors, {skipped} not run (class long/wall without --slow), "
        f"{len(runner.done)} commands in {time.monotonic() - t0:.1f} s",
        file=sys.stderr,
    )
    if errors:
        return 2
    return 1 if (moved and mode == "check") else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
