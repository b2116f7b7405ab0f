#!/usr/bin/env bash
# The tiptoebot's trade-off: the tuned time to catch against the torque limit (at
# --margin-iii -4) and against the margin of (iii) (at 11 N m), with the 0.2 rad window of
# the README's tuned row, each search started at that row's gains. One `tune --json` per
# point; the CSV gets one row per point (the 90% quantile over the 9 starts and the run from
# (37)), and `plot-tradeoff` draws tradeoff.png and .svg beside it. Needs jq. Usage: scripts/tradeoff/tiptoebot.sh [OUT.csv] (default
# scripts/tradeoff/tiptoebot.csv); UNDERACTUATED=path/to/binary to skip cargo.
set -euo pipefail
out=${1:-scripts/tradeoff/tiptoebot.csv}
bin=${UNDERACTUATED:-}
if [ -z "$bin" ]; then
    cargo build --release --quiet
    bin=target/release/underactuated
fi
start="kp=29.85,15.02 kd=4.963,1.042 kc=1.547,0.02841 ke=2.2"
common=(--switch-angle 0.2 --switch-q1 0.2 --horizon 10 --budget 200 --threads 2 --json)
echo "limit_n_m,margin_iii,quantile_90_s,x0_level_set_s,x0_caught_s,x0_brakings,x0_peak_n_m,caught_of_9,evaluations,wall_s,gains" > "$out"
point() {
    "$bin" tune tiptoebot --torque-limit "$1" --margin-iii "$2" --gains "$start" "${common[@]}" |
        jq -r --arg l "$1" --arg m "$2" '[$l, $m, .objective, (.starts[0].t_level_set // "NA"),
            (.starts[0].t_caught // "NA"), .starts[0].brakings, .starts[0].peak_torque,
            ([.starts[] | select(.t_caught != null)] | length), .evaluations, .wall_seconds,
            .gains_arg] | @csv' >> "$out"
}
for limit in 7 8 9 11 15; do point "$limit" -4; done
for margin in -3.5 -3 -2.5 -2; do point 11 "$margin"; done
"$bin" plot-tradeoff "$out" --out "$(dirname "$out")"
echo "wrote $out"
