#!/usr/bin/env bash
# A run of paper-velocity without and with one output, alternated PAIRS times
# (BENCHMARKS.md, "MCAP recordings" and "Browser views"): per side the command's time,
# its peak memory and the loop's own wall_s (summary.json), each as median [min, max],
# and the median of each pair's wall_s ratio. WHAT is `mcap` (an MCAP recording) or
# `replay` (replay.html).
#   tests/bench/with_and_without.sh target/release/pivot [PAIRS=12] [WHAT=mcap]
set -euo pipefail
pivot=${1:?the pivot program}
pairs=${2:-12}
what=${3:-mcap}
scene="$(dirname "$0")/../../scenes/paper-velocity.toml"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$pairs"); do
    for side in without with; do
        rm -rf "$tmp/$side"
        case "$what/$side" in
            mcap/without) extra=() ;;
            mcap/with) extra=(--mcap "$tmp/$side/run.mcap") ;;
            replay/without) extra=(--set outputs.replay=false) ;;
            replay/with) extra=(--set outputs.replay=true) ;;
            *) echo "WHAT must be mcap or replay, not $what" >&2; exit 2 ;;
        esac
        /usr/bin/time -f "%e %M" -o "$tmp/time" "$pivot" run "$scene" --out "$tmp/$side" "${extra[@]}" -q >/dev/null
        wall=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['wall_s'])" "$tmp/$side/summary.json")
        echo "$side $(cat "$tmp/time") $wall" >> "$tmp/rows"
    done
done
python3 - "$tmp/rows" <<'PY'
import statistics as st, sys
rows = [line.split() for line in open(sys.argv[1])]
def spread(xs):
    return f"{st.median(xs):.3f} [{min(xs):.3f}, {max(xs):.3f}]"
for side in ("without", "with"):
    mine = [r for r in rows if r[0] == side]
    print(f"{side:8s} command {spread([float(r[1]) for r in mine])} s, "
          f"RSS {st.median(int(r[2]) for r in mine) / 1e3:.1f} MB, wall_s {spread([float(r[3]) for r in mine])} s")
ratios = [float(b[3]) / float(a[3]) for a, b in zip(rows[0::2], rows[1::2])]
print(f"pairwise wall_s ratio {spread(ratios)}")
PY
