#!/usr/bin/env bash
# Times CasADi's generated C of every system with the lean harness (harness.c), from the C
# files the race's build script wrote. Usage:
#   casadi-race/lean/lean.sh [target-dir]     (default target; the race must be built first:
#   cargo bench -p casadi-race --features casadi --bench race --no-run)
# Set CFLAGS (default -O3) to try other flags, e.g. CFLAGS="-O3 -march=native".
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
target=${1:-$here/../../target}
out=$(ls -td "$target"/release/build/casadi-race-*/out 2>/dev/null | while read -r d; do
    [[ -f $d/systems.rs ]] && echo "$d" && break; done)
[[ -n $out ]] || { echo "lean.sh: no casadi-race build output under $target/release; build the race first" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cflags=${CFLAGS:--O3}
echo "lean.sh: C from $out, gcc $cflags; $(uptime)"
# `pub mod <module>` is followed by its `pub const N: usize = <n>;`.
grep -A3 '^pub mod ' "$out/systems.rs" | grep -o 'pub mod [a-z0-9_]*\|N: usize = [0-9]*' | paste - - |
while read -r _ _ module _ _ _ n; do
    for variant in "" _folded _textbook; do
        sym=casadi_race_${module}${variant}
        [[ -f $out/$sym.c ]] || continue
        split=1; [[ $variant == _textbook ]] && split=0
        # shellcheck disable=SC2086
        gcc $cflags -DFN="$sym" -DN="$n" -DSPLIT=$split "$here/harness.c" "$out/$sym.c" -lm -o "$work/h"
        printf '%-32s %s\n' "$sym" "$("$work/h")"
    done
done
