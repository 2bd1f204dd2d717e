#!/usr/bin/env python3
"""Independent oracle for tests/io/mesh_file_test.cpp: counts read from glmark2's models without
Assimp (the library gimbal's mesh-file reader uses), Python standard library only.

bunny.obj: counts "v " and "f " lines, checks every face is a triangle, that there are no vn / vt
lines, that every position is referenced, that positions are distinct (as float32, which is what
the C++ test compares) and that no face is degenerate (a repeated index or a zero cross product).

3DS files: walks the chunks 0x4D4D main > 0x3D3D editor > 0x4000 named object > 0x4100 triangle
mesh > 0x4110 vertex list / 0x4120 face list, and 0x3D3D > 0xAFFF material > 0xA200 diffuse map >
0xA300 file name, and prints objects, vertices, faces, distinct referenced positions (float32,
unioned over the file's objects, as the C++ test unions its meshes), NaN / infinite coordinates
and texture names. A diffuse texture counts as missing as src/io/mesh_file.cpp decides: no file
named as given (backslashes read as '/') relative to the model's folder, nor its base name in
that folder, nor that base name in any letter case; each distinct reference is counted once.
(The C++ reader also counts a file that does not decode as missing; no model here names a file
that exists, so that case does not arise.)

Usage: mesh_counts.py [DATA_ROOT] [--check]
DATA_ROOT defaults to the checkout's data-cache/root (where scripts/fetch-data unpacks the Debian
packages); the models are DATA_ROOT/usr/share/glmark2/models/. --check compares against EXPECTED
(the numbers the C++ tests assert and their comment states) and exits 1 naming every mismatch,
0 when all match, 77 when the data is absent (a CTest SKIP_RETURN_CODE).
"""

import math
import os
import pathlib
import struct
import sys
import time

import oracle_check

DEFAULT_ROOT = str(pathlib.Path(__file__).resolve().parents[2] / "data-cache" / "root")
MODELS = "usr/share/glmark2/models"

# The numbers tests/io/mesh_file_test.cpp asserts (and its comment states), written once.
EXPECTED = {
    "bunny.obj": {
        "v lines": 34835, "f lines": 69666, "non-triangle faces": 0, "vn lines": 0,
        "vt lines": 0, "unreferenced positions": 0, "distinct positions": 34835,
        "degenerate faces": 0, "textures missing": 0,
    },
    "asteroid-high.3ds": {"objects": 1, "vertices": 24002, "faces": 48000,
                          "distinct referenced positions": 24002, "non-finite coordinates": 0},
    "asteroid-low.3ds": {"objects": 1, "vertices": 262, "faces": 480,
                         "distinct referenced positions": 242, "non-finite coordinates": 0},
    "cat.3ds": {"objects": 1, "vertices": 7340, "faces": 14348,
                "distinct referenced positions": 7340, "non-finite coordinates": 0},
    "cube.3ds": {"objects": 1, "vertices": 20, "faces": 12, "distinct referenced positions": 8,
                 "non-finite coordinates": 0, "materials": 1, "diffuse textures": "crate-base.b",
                 "textures resolved": 0, "textures missing": 1},
    "horse.3ds": {"objects": 1, "vertices": 3582, "faces": 7172,
                  "distinct referenced positions": 3582, "non-finite coordinates": 0},
}


def f32(x):
    """x rounded to float32, as the C++ reader stores it; -0.0 equals 0.0 as in C++."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def count_obj(path):
    r = {k: 0 for k in ("v lines", "f lines", "non-triangle faces", "vn lines", "vt lines",
                        "degenerate faces")}
    positions, faces = [], []
    with open(path, "rb") as f:
        for line in f:
            fields = line.split()
            if not fields:
                continue
            tag = fields[0]
            if tag == b"v":
                r["v lines"] += 1
                positions.append(tuple(f32(float(x)) for x in fields[1:4]))
            elif tag == b"f":
                r["f lines"] += 1
                if len(fields) != 4:
                    r["non-triangle faces"] += 1
                idx = []
                for x in fields[1:]:
                    i = int(x.split(b"/")[0])
                    idx.append(i - 1 if i > 0 else len(positions) + i)
                faces.append(idx)
            elif tag == b"vn":
                r["vn lines"] += 1
            elif tag == b"vt":
                r["vt lines"] += 1
    referenced = set()
    for idx in faces:
        referenced.update(idx)
        if len(set(idx)) < len(idx):
            r["degenerate faces"] += 1
            continue
        a, b, c = (positions[i] for i in idx[:3])
        u = [b[k] - a[k] for k in range(3)]
        v = [c[k] - a[k] for k in range(3)]
        if (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]) == (0, 0, 0):
            r["degenerate faces"] += 1
    r["unreferenced positions"] = sum(1 for i in range(len(positions)) if i not in referenced)
    r["distinct positions"] = len(set(positions))
    r["textures missing"] = 0  # no mtllib line: nothing to resolve
    return r


def chunks(data, start, end):
    """(id, body start, body end) of the chunks between start and end."""
    i = start
    while i + 6 <= end:
        cid, length = struct.unpack_from("<HI", data, i)
        if length < 6 or i + length > end:
            raise ValueError(f"chunk 0x{cid:04X} at {i} of length {length} overruns its parent")
        yield cid, i + 6, i + length
        i += length


def cstring(data, start, end):
    nul = data.index(b"\0", start, end)
    return data[start:nul].decode("latin-1"), nul + 1


def find_texture_file(folder, ref):
    """Mirror of FindTextureFile in src/io/mesh_file.cpp: the path or '' when not found."""
    ref = ref.replace("\\", "/")
    base = os.path.basename(ref)
    for candidate in (os.path.join(folder, ref), os.path.join(folder, base)):
        if os.path.isfile(candidate):
            return candidate
    for entry in os.listdir(folder):
        p = os.path.join(folder, entry)
        if os.path.isfile(p) and entry.lower() == base.lower():
            return p
    return ""


def count_3ds(path):
    data = open(path, "rb").read()
    objects, materials, textures = [], [], []  # textures: (material, map chunk id, name)
    for cid, s, e in chunks(data, 0, len(data)):
        if cid != 0x4D4D:
            continue
        for cid, s, e in chunks(data, s, e):
            if cid != 0x3D3D:
                continue
            for cid, s, e in chunks(data, s, e):
                if cid == 0x4000:
                    name, body = cstring(data, s, e)
                    obj = {"name": name, "vertices": [], "faces": []}
                    for cid, s2, e2 in chunks(data, body, e):
                        if cid != 0x4100:
                            continue
                        for cid, s3, e3 in chunks(data, s2, e2):
                            if cid == 0x4110:
                                (n,) = struct.unpack_from("<H", data, s3)
                                v = struct.unpack_from(f"<{3 * n}f", data, s3 + 2)
                                obj["vertices"] += [v[3 * k:3 * k + 3] for k in range(n)]
                            elif cid == 0x4120:
                                (n,) = struct.unpack_from("<H", data, s3)
                                f = struct.unpack_from(f"<{4 * n}H", data, s3 + 2)
                                obj["faces"] += [f[4 * k:4 * k + 3] for k in range(n)]
                    objects.append(obj)
                elif cid == 0xAFFF:
                    mname = ""
                    for cid, s2, e2 in chunks(data, s, e):
                        if cid == 0xA000:
                            mname = cstring(data, s2, e2)[0]
                        elif 0xA200 <= cid <= 0xA3FF:  # texture / bump / opacity ... map blocks
                            for cid2, s3, e3 in chunks(data, s2, e2):
                                if cid2 == 0xA300:
                                    textures.append((mname, cid, cstring(data, s3, e3)[0]))
                    materials.append(mname)
    r = {"objects": len(objects), "vertices": sum(len(o["vertices"]) for o in objects),
         "faces": sum(len(o["faces"]) for o in objects)}
    distinct, nonfinite, outOfRange = set(), 0, 0
    for o in objects:
        nonfinite += sum(1 for p in o["vertices"] for x in p if not math.isfinite(x))
        for face in o["faces"]:
            for i in face:
                if i >= len(o["vertices"]):
                    outOfRange += 1
                else:
                    distinct.add(o["vertices"][i])
    r["distinct referenced positions"] = len(distinct)
    r["face indices out of range"] = outOfRange
    r["non-finite coordinates"] = nonfinite
    r["materials"] = len(materials)
    diffuse = sorted({t for _, cid, t in textures if cid == 0xA200})
    r["diffuse textures"] = ", ".join(diffuse)
    folder = os.path.dirname(path)
    found = [t for t in diffuse if find_texture_file(folder, t)]
    r["textures resolved"] = len(found)
    r["textures missing"] = len(diffuse) - len(found)
    other = [f"{t} (0x{cid:04X}, {m})" for m, cid, t in textures if cid != 0xA200]
    if other:
        r["other texture maps"] = ", ".join(other)
    return r


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    check = "--check" in argv
    root = args[0] if args else DEFAULT_ROOT
    folder = os.path.join(root, MODELS)
    if not os.path.exists(os.path.join(folder, "bunny.obj")):
        print(f"no bunny.obj under {folder}: run scripts/fetch-data", file=sys.stderr)
        return 77
    mismatches = []
    for name in EXPECTED:
        start = time.monotonic()
        path = os.path.join(folder, name)
        r = count_obj(path) if name.endswith(".obj") else count_3ds(path)
        print(f"== {name} ({time.monotonic() - start:.2f} s)")
        for k, v in r.items():
            want = EXPECTED[name].get(k)
            mark = "" if want is None else ("  ok" if want == v else f"  MISMATCH: expected {want!r}")
            print(f"  {k:32} {v if v != '' else '(none)'!s:>14}{mark}")
        oracle_check.compare(name, r, EXPECTED[name], mismatches)
    return oracle_check.verdict(mismatches, check)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
