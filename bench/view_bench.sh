#!/usr/bin/env bash
# bench/view: gimbal view's frame times under Xvfb (started here), replaying a walk: ctf_inyard
# and oa_dm1 textured and lightmapped at 1280x720 and the bunny at 1920x1080, on 2 threads,
# quiet and with one core kept busy by another process. Frame times include presentation.
# Targets (#16): median at most 16.7 ms (60 fps), p99 at most 25 ms.
#   bench/view_bench.sh [build/release/apps/gimbal] [FRAMES]
set -eu
gimbal=${1:-build/release/apps/gimbal}
frames=${2:-600}
data=$(dirname "$0")/../data-cache/root
pk3=$data/usr/share/games/openarena/baseoa/pak1-maps.pk3
work=$(mktemp -d)
xvfb_pid=
busy_pid=
cleanup() {
  [[ -n $busy_pid ]] && kill "$busy_pid" 2>/dev/null
  [[ -n $xvfb_pid ]] && kill "$xvfb_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
Xvfb -displayfd 3 -screen 0 1920x1080x24 -nolisten tcp 3>"$work/display" 2>/dev/null &
xvfb_pid=$!
for _ in $(seq 50); do [[ -s $work/display ]] && break; sleep 0.1; done
export DISPLAY=":$(cat "$work/display")"

# The walk: forward at 60 frames a second, turning right and left, looking up and down.
python3 - "$work/walk.rec" "$frames" <<'PY'
import math, sys
path, n = sys.argv[1], int(sys.argv[2])
with open(path, "w") as f:
    f.write("gimbal-input 1\n0.0166666675 - 0 0 0 key:f\n")
    for i in range(n):
        dx = round(8 * math.sin(i / 40.0))
        dy = round(2 * math.sin(i / 23.0))
        f.write(f"0.0166666675 w {dx} {dy} 0\n")
PY

run() {  # run NAME SCENE SIZE
  "$gimbal" view "$2" --size "$3" --threads 2 --vsync off --replay "$work/walk.rec" \
    --stats "$work/$1.json" >/dev/null
  python3 - "$work/$1.json" "$1" "$3" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
m, p = j["frame_ms_median"], j["frame_ms_p99"]
verdict = "met" if m <= 16.7 and p <= 25.0 else "NOT met"
print(f"  {sys.argv[2]:<12} {sys.argv[3]:>9}  median {m:6.2f} ms  p99 {p:6.2f} ms "
      f"(render {j['render_ms_median']:.2f}, present {j['present_ms_median']:.2f}; "
      f"{j['frames']} frames; target 16.7 / 25: {verdict})")
PY
}

for load in quiet busy; do
  if [[ $load == busy ]]; then
    python3 -c "while True: pass" &
    busy_pid=$!
  fi
  echo "$load:"
  [[ -f $pk3 ]] && run "ctf_inyard" "$pk3:maps/ctf_inyard.bsp" 1280x720
  [[ -f $pk3 ]] && run "oa_dm1" "$pk3:maps/oa_dm1.bsp" 1280x720
  bunny=$data/usr/share/glmark2/models/bunny.obj
  [[ -f $bunny ]] && run "bunny" "$bunny" 1920x1080
done
