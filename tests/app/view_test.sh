#!/usr/bin/env bash
# gimbal view under Xvfb (started here): a replayed walk through a level, with a resize half
# way, re-recorded and replayed again, must end where the first run ended, never inside solid,
# and its last frame must equal `gimbal render` from the same camera, byte for byte. Without a
# display, and for a scene that fails to load, one error line and exit 1, no window.
set -u
gimbal=$1
data=${2:-}
fail=0
work=$(mktemp -d)
xvfb_pid=
cleanup() {
  [[ -n $xvfb_pid ]] && kill "$xvfb_pid" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT

# No display: one line, exit 1.
err=$(env -u DISPLAY -u WAYLAND_DISPLAY "$gimbal" view builtin:showcase 2>&1 >/dev/null)
code=$?
if [[ $code != 1 || $(wc -l <<<"$err") != 1 || ! $err =~ ^gimbal:\ error:.*display ]]; then
  echo "FAIL: without a display: exit $code, '$err'"; fail=1
else
  echo "ok: no display -> 1"
fi
# A scene that fails to load: the loader's line, before any window.
err=$(DISPLAY=:none "$gimbal" view "$work/missing.obj" 2>&1 >/dev/null)
code=$?
if [[ $code != 1 || $(wc -l <<<"$err") != 1 || ! $err =~ ^gimbal:\ error:.*missing.obj ]]; then
  echo "FAIL: a missing scene: exit $code, '$err'"; fail=1
else
  echo "ok: missing scene -> 1"
fi
printf 'gimbal-input 1\n0.5 q 0 0 0\n' > "$work/bad.rec"
err=$(DISPLAY=:none "$gimbal" view builtin:showcase --replay "$work/bad.rec" 2>&1 >/dev/null)
code=$?
if [[ $code != 1 || ! $err =~ bad.rec:.*unknown\ held\ key.*line\ 2 ]]; then
  echo "FAIL: a bad recording: exit $code, '$err'"; fail=1
else
  echo "ok: bad recording -> 1"
fi

pk3="$data/usr/share/games/openarena/baseoa/pak1-maps.pk3"
if [[ -z $data || ! -f $pk3 ]] || ! command -v Xvfb >/dev/null; then
  echo "skipped the window tests: no level data or no Xvfb"
  exit $fail
fi
Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp 3>"$work/display" 2>/dev/null &
xvfb_pid=$!
for _ in $(seq 50); do [[ -s $work/display ]] && break; sleep 0.1; done
export DISPLAY=":$(cat "$work/display")"
# Under AddressSanitizer: the X11 and D-Bus libraries SDL loads (and unloads again in SDL_Quit)
# keep allocations that LeakSanitizer reports as leaks, without a usable stack once unloaded.
# The runs with a window skip the leak check; the runs above, which open none, keep it.
export ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"

# Walk (F), turn right while walking for a second, resize to 400x300, then run and look
# around for another second at 30 frames a second.
{
  echo "gimbal-input 1"
  echo "0.0166666675 - 0 0 0 key:f"
  for _ in $(seq 60); do echo "0.0166666675 w 6 0 0"; done
  echo "0.0166666675 - 0 0 0 resize:400x300"
  for _ in $(seq 30); do echo "0.0333333351 w+shift -4 1 0"; done
} > "$work/walk.rec"
level="$pk3:maps/ctf_inyard.bsp"
printf 'gimbal-input 1\n0.0166666675 - 0 0 0\n' > "$work/still.rec"
"$gimbal" view "$level" --size 64x36 --vsync off --replay "$work/still.rec" \
  --stats "$work/start.json" >/dev/null || { echo "FAIL: a one-frame replay exited $?"; fail=1; }
"$gimbal" view "$level" --size 320x180 --vsync off --replay "$work/walk.rec" \
  --record "$work/again.rec" --stats "$work/one.json" --screenshot "$work/one.png" >/dev/null ||
  { echo "FAIL: the replayed walk exited $?"; fail=1; }
"$gimbal" view "$level" --size 320x180 --vsync off --replay "$work/again.rec" \
  --stats "$work/two.json" >/dev/null || { echo "FAIL: the second replay exited $?"; fail=1; }
python3 - "$work" <<'PY' || fail=1
import json, sys
w = sys.argv[1]
one, two, start = (json.load(open(f"{w}/{n}.json")) for n in ("one", "two", "start"))
ok = True
def check(cond, what):
    global ok
    print(("ok: " if cond else "FAIL: ") + what)
    ok = ok and cond
check(one["frames"] == 92 and two["frames"] == 92, "92 frames replayed")
check(one["walking"], "walking at the end")
check(one["frames_in_solid"] == 0 and two["frames_in_solid"] == 0, "never inside solid")
check(one["final_position"] == two["final_position"],
      f"the re-recorded replay ends where the first did: {one['final_position']}")
check((one["width"], one["height"]) == (400, 300), "drawn at the new size after the resize")
moved = sum((a - b) ** 2 for a, b in zip(one["final_position"], start["final_position"])) ** 0.5
check(moved > 100.0, f"it walked {moved:.0f} units from the spawn point")
c = one["camera"]
f = lambda v: ",".join(repr(x) for x in v)
open(f"{w}/render.args", "w").write(
    f"--eye {f(c['eye'])} --at {f(c['target'])} --up {f(c['up'])} --fov {c['fov_degrees']!r} "
    f"--near {c['near']!r} --far {c['far']!r} --size {one['width']}x{one['height']} "
    f"--shading {one['shading']}\n")
sys.exit(0 if ok else 1)
PY
# shellcheck disable=SC2046
"$gimbal" render "$level" $(cat "$work/render.args") --out "$work/render.png" >/dev/null &&
  cmp -s "$work/one.png" "$work/render.png" && echo "ok: the last frame equals gimbal render" ||
  { echo "FAIL: the last frame differs from gimbal render $(cat "$work/render.args")"; fail=1; }
exit $fail
