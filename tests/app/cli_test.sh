#!/usr/bin/env bash
# The command line's contract: --help and --version exit 0; usage errors (unknown commands or
# options, missing arguments) exit 2 with the usage; bad values, whether an option's validator
# or the command refuses them, and runtime errors exit 1 with one "gimbal: error:" line.
set -u
gimbal=$1
data=${2:-}
fail=0
expect() {  # expect CODE STDERR_REGEX ARGS...
  local want=$1 pattern=$2
  shift 2
  local err code
  err=$("$gimbal" "$@" 2>&1 >/dev/null)
  code=$?
  if [[ $code != "$want" ]]; then
    echo "FAIL: gimbal $* exited $code, expected $want"; fail=1
  elif [[ -n $pattern ]] && ! grep -Eq "$pattern" <<<"$err"; then
    echo "FAIL: gimbal $*: stderr '$err' does not match '$pattern'"; fail=1
  else
    echo "ok: gimbal $* -> $code"
  fi
}
expect 0 "" --help
expect 0 "" --version
[[ $("$gimbal" --version) =~ ^gimbal\ [0-9]+\.[0-9]+\.[0-9]+$ ]] || { echo "FAIL: --version output"; fail=1; }
expect 2 "" 
expect 2 "" no-such-command
expect 2 "" pipeline --no-such-flag
expect 1 "^gimbal: error: --fov: 'not-a-number'" pipeline --fov not-a-number
expect 1 "^gimbal: error: --size" pipeline --size 0x10
expect 1 "^gimbal: error: --size" pipeline --size 3x2x1
expect 1 "^gimbal: error: --fov" pipeline --fov 180
expect 0 "" pipeline
lines=$("$gimbal" pipeline --size 3x2 2>&1 >/dev/null | wc -l)
[[ $lines == 0 ]] || { echo "FAIL: pipeline wrote to stderr"; fail=1; }
lines=$("$gimbal" pipeline --size bad 2>&1 >/dev/null | wc -l)
[[ $lines == 1 ]] || { echo "FAIL: a runtime error must be one line, got $lines"; fail=1; }

# gimbal info on a real level (counts verified independently in tests/io/quake3_test.cpp).
if [[ -n $data ]]; then
  pk3="$data/usr/share/games/openarena/baseoa/pak1-maps.pk3"
  expect 0 "" info "$pk3:maps/oa_dm1.bsp"
  json=$("$gimbal" info --json "$pk3:maps/oa_dm1.bsp")
  for want in '"triangles": 7532' '"vertices": 8284' '"polygon": 882' '"cameras": 8' '"format": "quake3"'; do
    grep -q "$want" <<<"$json" || { echo "FAIL: info --json lacks $want"; fail=1; }
  done
  expect 1 "^gimbal: error: .*pak1-maps.pk3: no entry" info "$pk3:maps/missing.bsp"
  expect 1 "^gimbal: error: nowhere.bsp" info nowhere.bsp
  expect 1 "^gimbal: error: scene.xyz: unknown scene form" info scene.xyz
  expect 2 "" info
  expect 1 "^gimbal: error: --patch-level" info "$pk3:maps/oa_dm1.bsp" --patch-level 0
  # gimbal collide: ctf_inyard's floor is at y = -960 (its bounds' lowest point).
  moves=$(mktemp -d)
  printf '100 200 300 100 150 300\n\n100 200 300 100 -2000 300\n' > "$moves/m.txt"
  lvl="$pk3:maps/ctf_inyard.bsp"
  got=$("$gimbal" collide "$lvl" --radius 16 --moves "$moves/m.txt")
  want='{"fraction": 1, "point": [100, 150, 300], "normal": [0, 0, 0], "start_solid": false}
{"fraction": 0.5199432, "point": [100, -943.875, 300], "normal": [0, 1, 0], "start_solid": false}'
  [[ $got == "$want" ]] || { echo "FAIL: collide printed '$got'"; fail=1; }
  "$gimbal" collide "$lvl" --radius 0 --moves "$moves/m.txt" --slide --world brushes \
    --out "$moves/s.json" || { echo "FAIL: collide --slide"; fail=1; }
  grep -q '^{"end": \[100, -959.875, 300\], "path": \[\[100, 200, 300\], \[100, -959.875, 300\], .*"bumps": 1}$' \
    "$moves/s.json" || { echo "FAIL: collide --slide wrote '$(cat "$moves/s.json")'"; fail=1; }
  [[ $(wc -l < "$moves/s.json") == 2 ]] || { echo "FAIL: collide --slide lines"; fail=1; }
  printf '100 -970 300 100 0 300\n' > "$moves/solid.txt"  # starts 10 below the floor's top
  got=$("$gimbal" collide "$lvl" --radius 16 --moves "$moves/solid.txt")
  want='{"fraction": 0, "point": [100, -970, 300], "normal": [0, 1, 0], "start_solid": true}'
  [[ $got == "$want" ]] || { echo "FAIL: collide from solid printed '$got'"; fail=1; }
  printf '1 2 3 4 5 6\n1 2 3 4 5\n' > "$moves/bad.txt"
  expect 1 "^gimbal: error: .*bad.txt: line 2: expected six" collide "$lvl" --radius 1 --moves "$moves/bad.txt"
  printf '1 2 3 4 5 nan\n' > "$moves/nan.txt"
  expect 1 "^gimbal: error: .*nan.txt: line 1" collide "$lvl" --radius 1 --moves "$moves/nan.txt"
  expect 1 "^gimbal: error: --radius" collide "$lvl" --radius -1 --moves "$moves/m.txt"
  expect 1 "^gimbal: error: --radius" collide "$lvl" --radius 1e40 --moves "$moves/m.txt"
  expect 1 "^gimbal: error: --world" collide "$lvl" --radius 1 --moves "$moves/m.txt" --world some
  expect 1 "^gimbal: error: .*nowhere.txt: cannot open" collide "$lvl" --radius 1 --moves "$moves/nowhere.txt"
  expect 1 "^gimbal: error: --patch-level" collide "$lvl" --radius 1 --moves "$moves/m.txt" --patch-level 65
  expect 2 "" collide "$lvl" --moves "$moves/m.txt"
  expect 2 "" collide "$lvl" --radius 1
  rm -rf "$moves"
fi
# gimbal csg: a unit cube against a cube file overlapping it by a corner; non-closed inputs fail.
out=$(mktemp -d)
cube='v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n'
faces='f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\n'
printf "$cube$faces"'f 4 1 5 8\n' > "$out/c.obj"
printf "$cube$faces" > "$out/open.obj"  # one face missing
expect 0 "" csg builtin:cube union "$out/c.obj" -o "$out/u.obj"
v=$(grep -c '^v ' "$out/u.obj"); f=$(grep -c '^f ' "$out/u.obj")
# Two cubes overlapping by an eighth of each: at least 15 corners and 24 triangles.
[[ $v -ge 15 && $f -ge 24 && $f -le 500 ]] || { echo "FAIL: csg union wrote $v vertices, $f faces"; fail=1; }
"$gimbal" info "$out/u.obj" | grep -Eq "^triangles +$f$" || { echo "FAIL: csg union does not read back"; fail=1; }
expect 0 "" csg builtin:cube intersection "$out/c.obj" -o "$out/i.PLY"
grep -aq '^element vertex 8$' "$out/i.PLY" && grep -aq '^element face 12$' "$out/i.PLY" ||
  { echo "FAIL: csg intersection is not one box of 8 vertices and 12 triangles"; fail=1; }
expect 0 "" csg builtin:cube difference builtin:cube -o "$out/e.obj"
[[ $(grep -c '^f ' "$out/e.obj") == 0 ]] || { echo "FAIL: cube minus itself is not empty"; fail=1; }
expect 1 "^gimbal: error: B \(.*open.obj\): not closed: edge .* shared by 1 triangle" \
  csg builtin:cube difference "$out/open.obj" -o "$out/d.obj"
expect 1 "^gimbal: error: A \(builtin:showcase\): not closed" csg builtin:showcase union builtin:cube -o "$out/d.obj"
expect 1 "^gimbal: error: operation: 'xor'" csg builtin:cube xor builtin:cube -o "$out/d.obj"
expect 1 "^gimbal: error: -o: .*must end in .obj or .ply" csg builtin:cube union builtin:cube -o "$out/d.stl"
expect 1 "^gimbal: error: nowhere.obj" csg nowhere.obj union builtin:cube -o "$out/d.obj"
expect 1 "^gimbal: error: .*d.obj" csg builtin:cube union builtin:cube -o /nonexistent-dir/d.obj
expect 2 "" csg builtin:cube union builtin:cube
expect 2 "" csg builtin:cube union -o "$out/d.obj"
[[ ! -e $out/d.obj ]] || { echo "FAIL: a failed csg wrote its output"; fail=1; }
rm -rf "$out"
# gimbal collide on a closed mesh (builtin:cube, the box of half side 0.5 at the origin), through
# its polygon BSP: onto the top (touch at y = 0.75, t = 0.3125, backed off 0.125), from inside
# (start solid, out through +x, the nearest face), onto the +x face; then a slide down and along
# the top.
moves=$(mktemp -d)
printf '0 2 0 0 -2 0\n0.3 0 0 0 0 0\n2 0.1 0.1 -2 0.1 0.1\n' > "$moves/m.txt"
got=$("$gimbal" collide builtin:cube --radius 0.25 --moves "$moves/m.txt")
want='{"fraction": 0.28125, "point": [0, 0.875, 0], "normal": [0, 1, 0], "start_solid": false}
{"fraction": 0, "point": [0.3, 0, 0], "normal": [1, 0, 0], "start_solid": true}
{"fraction": 0.28125, "point": [0.875, 0.1, 0.1], "normal": [1, 0, 0], "start_solid": false}'
[[ $got == "$want" ]] || { echo "FAIL: collide builtin:cube printed '$got'"; fail=1; }
printf '0 2 0 3 -6 0\n' > "$moves/s.txt"
got=$("$gimbal" collide builtin:cube --radius 0.25 --moves "$moves/s.txt" --slide)
grep -Eq '^\{"end": \[2\.99999[0-9]*, 0\.8000[0-9]*, 0\], "path": \[.*\], "bumps": 1\}$' <<<"$got" ||
  { echo "FAIL: collide builtin:cube --slide printed '$got'"; fail=1; }
expect 1 "^gimbal: error: .*nowhere.txt: cannot open" collide builtin:cube --radius 1 --moves "$moves/nowhere.txt"
rm -rf "$moves"
# gimbal render: usage errors, bad values, and a real render with its statistics.
out=$(mktemp -d)
expect 2 "" render builtin:cube
expect 2 "" render builtin:cube --out "$out/a.png" --no-such-flag
expect 1 "^gimbal: error: --threads: 'many'" render builtin:cube --out "$out/a.png" --threads many
expect 1 "^gimbal: error: --frames" render builtin:cube --out "$out/a.png" --frames 0
expect 1 "^gimbal: error: --eye" render builtin:cube --out "$out/a.png" --eye 1,2
expect 1 "^gimbal: error: --eye: 'nan'" render builtin:cube --out "$out/a.png" --eye 1,nan,2
expect 1 "^gimbal: error: --background" render builtin:cube --out "$out/a.png" --background 1,x,0
expect 1 "^gimbal: error: --near" render builtin:cube --out "$out/a.png" --near -1
expect 1 "^gimbal: error: --shading: 'toon'" render builtin:cube --out "$out/a.png" --shading toon
expect 1 "^gimbal: error: --light" render builtin:cube --out "$out/a.png" --light spot:0,0,0
expect 1 "^gimbal: error: --size" render builtin:cube --out "$out/a.png" --size 10
expect 1 "^gimbal: error: --cull" render builtin:cube --out "$out/a.png" --cull both
expect 1 "^gimbal: error: --order" render builtin:cube --out "$out/a.png" --order foo
expect 0 "" render builtin:showcase --out "$out/b.png" --size 64x48 --order bsp --frames 2 \
  --stats "$out/b.json"
for want in '"order": "bsp"' '"bsp_ms":' '"bsp_pieces":' '"order_ms_median":'; do
  grep -q "$want" "$out/b.json" || { echo "FAIL: render --order bsp --stats lacks $want"; fail=1; }
done
expect 0 "" render builtin:showcase --out "$out/z.png" --size 64x48 --order zbuffer
[[ -s $out/b.png && -s $out/z.png ]] || { echo "FAIL: render --order wrote no image"; fail=1; }
expect 1 "^gimbal: error: --near" render builtin:cube --out "$out/a.png" --near 5 --far 1
expect 1 "^gimbal: error: builtin:nope" render builtin:nope --out "$out/a.png"
expect 1 "^gimbal: error: .*a.png" render builtin:cube --out /nonexistent-dir/a.png
expect 0 "" render builtin:showcase --out "$out/s.png" --size 64x48 --shading flat,phong \
  --light dir:0,-1,1 --light point:0,2,0:1,1,1:50:1,0,0 --light spot:0,3,-3:0,-1,1:20,40 \
  --frames 2 --threads 2 --stats "$out/s.json" --depth "$out/d.pfm"
for want in '"triangles":' '"width": 64' '"height": 48' '"threads": 2' '"frames": 2' \
            '"frame_ms_best":' '"frame_ms_median":' '"stage_ms_median":'; do
  grep -q "$want" "$out/s.json" || { echo "FAIL: render --stats lacks $want"; fail=1; }
done
[[ -s $out/s.png && -s $out/d.pfm ]] || { echo "FAIL: render wrote no image"; fail=1; }

# gimbal trace: bad values, every output, statistics, a crop, and Ctrl-C.
expect 2 "" trace builtin:cube
expect 1 "^gimbal: error: --accel: 'octree'" trace builtin:cube --out "$out/t.png" --accel octree
expect 1 "^gimbal: error: --aov" trace builtin:cube --out "$out/t.png" --aov albedo
expect 1 "^gimbal: error: --spp" trace builtin:cube --out "$out/t.png" --spp 0
expect 1 "^gimbal: error: --filter" trace builtin:cube --out "$out/t.png" --filter gauss
expect 1 "^gimbal: error: --max-depth" trace builtin:cube --out "$out/t.png" --max-depth -1
expect 1 "^gimbal: error: --crop" trace builtin:cube --out "$out/t.png" --crop 1,2,3
expect 1 "^gimbal: error: --crop" trace builtin:cube --out "$out/t.png" --size 64x48 --crop 0,0,65,10
expect 1 "^gimbal: error: --crop" trace builtin:cube --out "$out/t.png" --crop 5,5,5,9
expect 1 "^gimbal: error: --near" trace builtin:cube --out "$out/t.png" --near -1
expect 1 "^gimbal: error: --near/--far" trace builtin:cube --out "$out/t.png" --near 5 --far 1
expect 1 "^gimbal: error: --out" trace builtin:cube --out "$out/t.jpg"
expect 1 "^gimbal: error: --light" trace builtin:cube --out "$out/t.png" --light spot:0,0,0
expect 1 "^gimbal: error: --eye/--at" trace builtin:cube --out "$out/t.png" --eye 1,1,1 --at 1,1,1
expect 1 "^gimbal: error: .*t.png" trace builtin:cube --out /nonexistent-dir/t.png
for a in color depth normal triangle ao; do
  expect 0 "" trace builtin:showcase --out "$out/t-$a.png" --size 48x32 --aov $a --ao-samples 4 --quiet
  expect 0 "" trace builtin:showcase --out "$out/t-$a.pfm" --size 48x32 --aov $a --ao-samples 4 --quiet
  [[ -s $out/t-$a.png && -s $out/t-$a.pfm ]] || { echo "FAIL: trace --aov $a wrote no image"; fail=1; }
done
for a in depth triangle ao; do
  [[ $(head -n 1 "$out/t-$a.pfm") == Pf ]] || { echo "FAIL: trace --aov $a: not a Pf file"; fail=1; }
done
for a in color normal; do
  [[ $(head -n 1 "$out/t-$a.pfm") == PF ]] || { echo "FAIL: trace --aov $a: not a PF file"; fail=1; }
done
# 48 x 32 single-channel floats after the three header lines.
[[ $(stat -c %s "$out/t-depth.pfm") -ge $((48 * 32 * 4)) ]] || { echo "FAIL: trace depth.pfm size"; fail=1; }
expect 0 "" trace builtin:showcase --out "$out/t.png" --size 48x32 --spp 4 --filter tent \
  --max-depth 3 --accel brute --frames 2 --threads 2 --stats "$out/t.json" --quiet
for want in '"triangles":' '"accel": "brute"' '"build_ms":' '"render_ms_median":' \
            '"render_ms_min":' '"primary_rays": 6144' '"hits":' '"rays":' '"mrays_per_s":' \
            '"shadow_rays":' '"threads": 2' '"frames": 2'; do
  grep -q "$want" "$out/t.json" || { echo "FAIL: trace --stats lacks $want"; fail=1; }
done
expect 0 "" trace builtin:showcase --out "$out/c.png" --size 48x32 --crop 8,4,40,20 --quiet \
  --stats "$out/c.json"
grep -q '"width": 32' "$out/c.json" && grep -q '"height": 16' "$out/c.json" ||
  { echo "FAIL: trace --crop size"; fail=1; }
# Ctrl-C: a slow frame stops, keeps the tiles done in its image, and says so (exit 130).
"$gimbal" trace builtin:showcase --out "$out/slow.png" --size 320x180 --spp 4096 --quiet \
  2> "$out/slow.err" > /dev/null &
pid=$!
for _ in $(seq 1 120); do
  sleep 0.5
  kill -0 "$pid" 2>/dev/null || break
  kill -INT "$pid" 2>/dev/null
done
kill -0 "$pid" 2>/dev/null && { kill -KILL "$pid"; echo "FAIL: trace ignored SIGINT"; fail=1; }
wait "$pid"
code=$?
[[ $code == 130 ]] || { echo "FAIL: an interrupted trace exited $code, expected 130"; fail=1; }
grep -Eq '^gimbal: interrupted: [0-9]+ of 240 tiles done' "$out/slow.err" ||
  { echo "FAIL: an interrupted trace said '$(cat "$out/slow.err")'"; fail=1; }
[[ -s $out/slow.png ]] || { echo "FAIL: an interrupted trace wrote no image"; fail=1; }

# gimbal bsp: build a tree, read it back, refuse what is not one.
expect 0 "" bsp build builtin:showcase -o "$out/t.gbsp" --stats "$out/t.json"
stats=$("$gimbal" bsp stats "$out/t.gbsp" --json)
for want in '"nodes":' '"max_depth":' '"polygons_in":' '"polygons_out":' '"splits":' \
            '"build_ms":' '"solid_leaves":'; do
  grep -q "$want" <<<"$stats" || { echo "FAIL: bsp stats --json lacks $want"; fail=1; }
  grep -q "$want" "$out/t.json" || { echo "FAIL: bsp build --stats lacks $want"; fail=1; }
done
[[ $("$gimbal" bsp stats "$out/t.gbsp" | head -1) == nodes* ]] || { echo "FAIL: bsp stats"; fail=1; }
head -c 100 "$out/t.gbsp" > "$out/cut.gbsp"
expect 1 "^gimbal: error: .*cut.gbsp: the counts need" bsp stats "$out/cut.gbsp"
expect 1 "^gimbal: error: .*s.json: not a .gbsp file" bsp stats "$out/s.json"
expect 1 "^gimbal: error: .*missing.gbsp: no such file" bsp stats "$out/missing.gbsp"
expect 1 "^gimbal: error: builtin:nope" bsp build builtin:nope -o "$out/x.gbsp"
expect 1 "^gimbal: error: --candidates" bsp build builtin:cube -o "$out/x.gbsp" --candidates 0
expect 2 "" bsp
expect 2 "" bsp build builtin:cube
rm -rf "$out"
exit $fail
