#!/usr/bin/env python3
"""Tests of results.py on a page of its own and a stand-in binary (no build needed):
a figure that moved fails --check naming page, line, old and new; --write rewrites only it;
class long/wall markers are left to --slow; a marker that matches twice is an error.

    python3 scripts/results/test_results.py
"""

import contextlib
import io
import os
import stat
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import results  # noqa: E402

FAKE = """#!/bin/sh
# Prints a fixed JSON summary; `sweep ... --out DIR` writes DIR/runs.csv instead.
if [ "$1" = sweep ]; then
  for a in "$@"; do d=$a; done
  printf 'index,end,t_switch\\n0,caught,2.5\\n1,caught,4.25\\n2,not caught,\\n' > "$d/runs.csv"
  exit 0
fi
echo '{"t_switch": 3.2249, "peak_torque": [10.46, 3.05], "basin": {"rho": 4.0441}, "caught": true}'
"""

PAGE = """# A page

<!-- results: cmd="simulate x --json" fig="caught at {t_switch:.2f} s" -->
<!-- results: cmd="simulate x --json" fig="peak {max(peak_torque):.2f} N m" -->
The run is caught at 3.22 s with a
peak 10.46 N m.

<!-- results: cmd="simulate x --json" fig="| x | {basin.rho:.2f} | {caught} |" -->
| system | rho | caught |
|---|---:|---|
| x | 4.05 | yes |

<!-- results: cmd="sweep x --out OUT" csv="runs.csv" where="end=caught" fig="{len(t_switch)} caught, worst {max(t_switch):.2f} s" -->
```text
-> 2 caught, worst 4.25 s
```

<!-- results: cmd="simulate x --json --slow" class="wall" fig="took {t_switch:.1f} s" -->
It took 9.9 s.
"""


class Results(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        d = Path(self.dir.name)
        self.bin = d / "fake"
        self.bin.write_text(FAKE)
        self.bin.chmod(self.bin.stat().st_mode | stat.S_IXUSR)
        # Pages must lie under the repository for their names; a scratch folder there.
        self.pages = Path(tempfile.mkdtemp(dir=results.ROOT / "target", prefix="results-test-"))
        self.page = self.pages / "page.md"
        self.page.write_text(PAGE)

    def tearDown(self):
        for p in self.pages.iterdir():
            p.unlink()
        self.pages.rmdir()
        self.dir.cleanup()

    def main(self, *args):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = results.main([*args, "--bin", str(self.bin), str(self.page)])
        return rc, out.getvalue(), err.getvalue()

    def test_a_moved_figure_fails_the_check_with_page_line_old_and_new(self):
        rc, out, err = self.main("--check")
        self.assertEqual(rc, 1, err)
        # Only the table's rho moved (4.05 printed, 4.04 computed); the rest match.
        lines = out.strip().splitlines()
        self.assertEqual(len(lines), 1, out)
        self.assertIn("page.md:11: moved: 4.05 -> 4.04", lines[0])
        self.assertIn("4 figure markers checked, 1 moved", err)
        self.assertIn("1 not run", err)

    def test_write_rewrites_the_moved_figure_only_and_then_the_check_passes(self):
        rc, _, err = self.main("--write")
        self.assertEqual(rc, 0, err)
        text = self.page.read_text()
        self.assertEqual(text, PAGE.replace("| x | 4.05 |", "| x | 4.04 |"))
        rc, out, err = self.main("--check")
        self.assertEqual(rc, 0, out + err)

    def test_wall_times_are_rewritten_only_by_write_slow(self):
        rc, _, err = self.main("--check", "--slow")
        self.assertEqual(rc, 1, err)
        self.assertIn("1 not run", err)
        rc, _, err = self.main("--write", "--slow")
        self.assertEqual(rc, 0, err)
        self.assertIn("It took 3.2 s.", self.page.read_text())

    def test_a_marker_matching_twice_or_not_at_all_is_an_error(self):
        self.page.write_text(
            '<!-- results: cmd="simulate x --json" fig="{t_switch:.2f} s" -->\n'
            "3.22 s and 3.22 s\n"
        )
        rc, _, err = self.main("--check")
        self.assertEqual(rc, 2)
        self.assertIn("matches 2 times", err)
        self.page.write_text(
            '<!-- results: cmd="simulate x --json" fig="at {t_switch:.2f} s" -->\nnothing\n'
        )
        rc, _, err = self.main("--check")
        self.assertEqual(rc, 2)
        self.assertIn("matches 0 times", err)

    def test_unknown_attributes_and_paths_are_errors(self):
        self.page.write_text('<!-- results: cmd="x" fig="{a}" colour="red" -->\nx 1\n')
        rc, _, err = self.main("--check")
        self.assertEqual(rc, 2)
        self.assertIn("unknown attribute `colour`", err)
        self.page.write_text('<!-- results: cmd="simulate x" fig="rho {basin.mu:.2f}" -->\nrho 1.00\n')
        rc, _, err = self.main("--check")
        self.assertEqual(rc, 2)
        self.assertIn("no `basin.mu`", err)


if __name__ == "__main__":
    os.makedirs(results.ROOT / "target", exist_ok=True)
    unittest.main()
