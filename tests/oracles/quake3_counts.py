#!/usr/bin/env python3
"""Independent oracle for tests/io/quake3_test.cpp: counts read from OpenArena's Quake III levels.

Reads IBSP version 46 levels straight out of the .pk3 archives with zipfile + struct only (no
code shared with src/io/quake3.cpp, no third-party modules) and prints, per map: faces by type,
vertices and triangles of the polygon and mesh faces, 3x3 patch pieces, entities by classname,
spawn points, textures used / resolved / missing, (texture, lightmap) pairs and lightmaps.

Rules mirrored from the C++ reader (src/io/quake3.cpp, src/io/pk3.cpp), stated here so the two
can be compared:
  * Drawn faces are types 1 (polygon), 2 (patch) and 3 (mesh); billboards (4) are only counted.
  * A material is a distinct (texture index, lightmap index) pair over drawn faces, with every
    negative lightmap index folded to -1.
  * "Textures used" are the distinct texture *indices* of those pairs. Each is looked up as
    NAME + ".tga", then NAME + ".jpg"; for each extension the map's own archive is searched
    first, then the other .pk3 files of its folder sorted by path. Entry names match
    case-insensitively (libzip's zip_name_locate with ZIP_FL_NOCASE), the full path, no
    directory stripping. The C++ reader also needs the image to decode (and the level's decoded
    textures to stay under 1 GiB); this script cannot decode without third-party modules, so it
    accepts an entry whose bytes read intact (zipfile's CRC check) and whose header is a
    plausible TGA (type 1/2/3/9/10/11, non-zero size) or JPEG (SOI marker and an SOF segment),
    and it sums width * height * 4 * 4/3 against the same 1 GiB budget.
  * Entities are { "key" "value" ... } blocks up to the lump's first NUL; // comments are
    skipped; a repeated key keeps its last value; an entity without a classname counts under "".
  * Cameras come from info_player_deathmatch, info_player_start, team_CTF_redspawn and
    team_CTF_bluespawn; lights from "light" entities.
  * Scene textures = lightmaps + resolved textures + 1 shared checker if any texture is missing.

Stored-normals check (ctf_inyard): for every polygon face's stored triangle (a, b, c) with a
non-zero cross product, the sign of ((b - a) x (c - a)) . face normal, in Quake's own frame.

Usage: quake3_counts.py [DATA_ROOT] [--check]
DATA_ROOT defaults to the checkout's data-cache/root (where scripts/fetch-data unpacks the Debian
packages); the archives are DATA_ROOT/usr/share/games/openarena/baseoa/*.pk3. --check compares
against EXPECTED (the numbers the C++ tests assert) and exits 1 naming every mismatch, 0 when all
match, 77 when the data is absent (a CTest SKIP_RETURN_CODE).
"""

import os
import pathlib
import struct
import sys
import time

import oracle_check
import zipfile

DEFAULT_ROOT = str(pathlib.Path(__file__).resolve().parents[2] / "data-cache" / "root")
BASEOA = "usr/share/games/openarena/baseoa"
MAP_ARCHIVE = "pak1-maps.pk3"
MAPS = ["oa_dm1", "ctf_inyard"]
SPAWNS = ["info_player_deathmatch", "info_player_start", "team_CTF_redspawn", "team_CTF_bluespawn"]
MAX_TEXTURE_BYTES = 1 << 30

# The numbers tests/io/quake3_test.cpp asserts (and its comment states), written once.
EXPECTED = {
    "oa_dm1": {
        "faces": 902, "polygon faces": 882, "patch faces": 0, "mesh faces": 10,
        "billboard faces": 10, "other faces": 0, "patch 3x3 pieces": 0,
        "polygon/mesh vertices": 8284, "polygon/mesh triangles": 7532,
        "entities": 74, "info_player_deathmatch": 7, "info_player_start": 1,
        "cameras": 8, "lights": 0,
        "textures used": 31, "textures resolved": 27, "textures missing": 4,
        "materials": 101, "lightmaps": 14, "scene textures": 42,
    },
    "ctf_inyard": {
        "faces": 5348, "polygon faces": 4664, "patch faces": 212, "mesh faces": 0,
        "billboard faces": 472, "patch 3x3 pieces": 388,
        "polygon/mesh vertices": 28192, "polygon/mesh triangles": 16932,
        "entities": 309, "info_player_deathmatch": 10, "team_CTF_redspawn": 11,
        "team_CTF_bluespawn": 11, "cameras": 32,
        "textures used": 55, "textures resolved": 47, "textures missing": 8,
        "materials": 710, "lightmaps": 78,
        "stored triangles facing the normal": 0,  # every one must face away from it
    },
}

LUMP_ENTITIES, LUMP_TEXTURES, LUMP_VERTEXES, LUMP_MESHVERTS, LUMP_FACES, LUMP_LIGHTMAPS = (
    0, 1, 10, 11, 13, 14)


class Archives:
    """Case-insensitive entry lookup over one archive, as libzip's ZIP_FL_NOCASE does."""

    def __init__(self, path):
        self.path = path
        self.zip = zipfile.ZipFile(path)
        self.byLower = {}
        for info in self.zip.infolist():
            self.byLower.setdefault(info.filename.lower(), info)

    def read(self, name):
        info = self.byLower.get(name.lower())
        if info is None:
            return None
        try:
            return self.zip.read(info)  # raises on a CRC mismatch
        except (zipfile.BadZipFile, OSError, NotImplementedError):
            return b""


def image_size(name, data):
    """(width, height) when the bytes look like a TGA / JPEG the reader could decode, else None."""
    if name.lower().endswith(".tga"):
        if len(data) < 18:
            return None
        imageType = data[2]
        w, h = struct.unpack_from("<HH", data, 12)
        if imageType not in (1, 2, 3, 9, 10, 11) or w == 0 or h == 0:
            return None
        return w, h
    if len(data) < 4 or data[:2] != b"\xff\xd8":
        return None
    i = 2
    while i + 4 <= len(data):
        if data[i] != 0xFF:
            return None
        marker = data[i + 1]
        if marker == 0xFF:
            i += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            i += 2
            continue
        (length,) = struct.unpack_from(">H", data, i + 2)
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            if i + 9 > len(data):
                return None
            h, w = struct.unpack_from(">HH", data, i + 5)
            return (w, h) if w and h else None
        if marker in (0xD9, 0xDA):
            return None
        i += 2 + length
    return None


def parse_entities(text):
    """List of dicts from the entity lump's { "key" "value" } blocks (mirrors the C++ rules)."""
    nul = text.find(b"\0")
    if nul >= 0:
        text = text[:nul]
    n, i, out = len(text), 0, []

    def skip():
        nonlocal i
        while True:
            while i < n and text[i] <= 0x20:
                i += 1
            if text.startswith(b"//", i):
                while i < n and text[i] != 0x0A:
                    i += 1
            else:
                return

    def quoted():
        nonlocal i
        if i >= n or text[i] != 0x22:
            raise ValueError(f"entities: expected a quoted string at {i}")
        end = text.find(b'"', i + 1)
        if end < 0:
            raise ValueError(f"entities: unterminated string at {i}")
        s = text[i + 1:end].decode("latin-1")
        i = end + 1
        return s

    while True:
        skip()
        if i >= n:
            return out
        if text[i] != 0x7B:
            raise ValueError(f"entities: expected '{{' at {i}")
        i += 1
        fields = {}
        while True:
            skip()
            if i >= n:
                raise ValueError("entities: missing '}'")
            if text[i] == 0x7D:
                i += 1
                break
            key = quoted()
            skip()
            fields[key] = quoted()
        out.append(fields)


def count_map(baseoa, name, normals):
    mapArchive = os.path.join(baseoa, MAP_ARCHIVE)
    own = Archives(mapArchive)
    bsp = own.read(f"maps/{name}.bsp")
    if not bsp:
        raise SystemExit(f"no maps/{name}.bsp in {mapArchive}")
    if bsp[:4] != b"IBSP" or struct.unpack_from("<i", bsp, 4)[0] != 46:
        raise SystemExit(f"{name}: not an IBSP version 46 file")
    lumps = [struct.unpack_from("<ii", bsp, 8 + 8 * i) for i in range(17)]

    def lump(i, size):
        off, length = lumps[i]
        if length % size:
            raise SystemExit(f"{name}: lump {i} length {length} is not a multiple of {size}")
        return off, length // size

    texOff, texCount = lump(LUMP_TEXTURES, 72)
    textureNames = [bsp[texOff + 72 * i:texOff + 72 * i + 64].split(b"\0")[0].decode("latin-1")
                    for i in range(texCount)]
    vOff, vCount = lump(LUMP_VERTEXES, 44)
    mvOff, mvCount = lump(LUMP_MESHVERTS, 4)
    meshVerts = struct.unpack_from(f"<{mvCount}i", bsp, mvOff)
    fOff, fCount = lump(LUMP_FACES, 104)
    _, lightmaps = lump(LUMP_LIGHTMAPS, 128 * 128 * 3)

    r = {"faces": fCount}
    kinds = {1: "polygon faces", 2: "patch faces", 3: "mesh faces", 4: "billboard faces"}
    for k in list(kinds.values()) + ["other faces"]:
        r[k] = 0
    r["patch 3x3 pieces"] = r["polygon/mesh vertices"] = r["polygon/mesh triangles"] = 0
    pairs = {}  # (texture, lightmap) -> first-seen order
    front = back = flat = 0
    for fi in range(fCount):
        (tex, _effect, ftype, firstV, numV, firstMv, numMv, lm) = struct.unpack_from(
            "<8i", bsp, fOff + 104 * fi)
        nx, ny, nz = struct.unpack_from("<3f", bsp, fOff + 104 * fi + 84)
        pw, ph = struct.unpack_from("<2i", bsp, fOff + 104 * fi + 96)
        r[kinds.get(ftype, "other faces")] += 1
        if ftype not in (1, 2, 3):
            continue
        pairs.setdefault((tex, lm if lm >= 0 else -1), len(pairs))
        if ftype == 2:
            r["patch 3x3 pieces"] += ((pw - 1) // 2) * ((ph - 1) // 2)
            continue
        r["polygon/mesh vertices"] += numV
        r["polygon/mesh triangles"] += numMv // 3
        if normals and ftype == 1:
            for t in range(numMv // 3):
                p = [struct.unpack_from("<3f", bsp, vOff + 44 * (firstV + meshVerts[firstMv + 3 * t + k]))
                     for k in range(3)]
                u = [p[1][k] - p[0][k] for k in range(3)]
                v = [p[2][k] - p[0][k] for k in range(3)]
                cx, cy, cz = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                              u[0] * v[1] - u[1] * v[0])
                if cx == 0 and cy == 0 and cz == 0:
                    flat += 1
                    continue
                d = cx * nx + cy * ny + cz * nz
                if d > 0:
                    front += 1
                else:
                    back += 1
    r["materials"] = len(pairs)
    r["lightmaps"] = lightmaps
    if normals:
        r["stored triangles facing the normal"] = front
        r["stored triangles facing away"] = back
        r["stored triangles degenerate"] = flat

    eOff, eLen = lumps[LUMP_ENTITIES]
    entities = parse_entities(bsp[eOff:eOff + eLen])
    r["entities"] = len(entities)
    byClass = {}
    for e in entities:
        cls = e.get("classname", "")
        byClass[cls] = byClass.get(cls, 0) + 1
    for cls in SPAWNS:
        r[cls] = byClass.get(cls, 0)
    r["cameras"] = sum(byClass.get(c, 0) for c in SPAWNS)
    r["lights"] = byClass.get("light", 0)

    # Textures: the map's archive first, then its siblings sorted by path.
    siblings = sorted(os.path.join(baseoa, f) for f in os.listdir(baseoa)
                      if f.lower().endswith(".pk3") and f != MAP_ARCHIVE)
    archives = [own] + [Archives(p) for p in siblings]
    used = sorted({t for t, _ in pairs}, key=lambda t: min(o for k, o in pairs.items() if k[0] == t))
    budget, found, missing = 0, [], []
    for t in used:
        tname = textureNames[t]
        where = None
        for ext in (".tga", ".jpg"):
            for a in archives:
                data = a.read(tname + ext)
                if data is None:
                    continue
                size = image_size(tname + ext, data)
                if size is None:
                    continue
                cost = size[0] * size[1] * 4 // 3 * 4
                if budget + cost > MAX_TEXTURE_BYTES:
                    continue
                budget += cost
                where = f"{os.path.basename(a.path)}:{a.byLower[(tname + ext).lower()].filename}"
                break
            if where:
                break
        (found if where else missing).append((tname, where))
    r["textures used"] = len(used)
    r["textures resolved"] = len(found)
    r["textures missing"] = len(missing)
    r["scene textures"] = lightmaps + len(found) + (1 if missing else 0)
    return r, byClass, found, missing


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    check = "--check" in argv
    verbose = "--verbose" in argv or "-v" in argv
    root = args[0] if args else DEFAULT_ROOT
    baseoa = os.path.join(root, BASEOA)
    if not os.path.exists(os.path.join(baseoa, MAP_ARCHIVE)):
        print(f"no {MAP_ARCHIVE} under {baseoa}: run scripts/fetch-data", file=sys.stderr)
        return 77
    mismatches = []
    for name in MAPS:
        start = time.monotonic()
        r, byClass, found, missing = count_map(baseoa, name, normals=(name == "ctf_inyard"))
        print(f"== maps/{name}.bsp ({time.monotonic() - start:.1f} s)")
        for k, v in r.items():
            want = EXPECTED.get(name, {}).get(k)
            mark = "" if want is None else ("  ok" if want == v else f"  MISMATCH: expected {want}")
            print(f"  {k:36} {v:>8}{mark}")
        print("  entities by classname: " +
              ", ".join(f"{c or '(none)'} {n}" for c, n in sorted(byClass.items())))
        print("  missing textures: " + ", ".join(t for t, _ in missing))
        if verbose:
            for t, w in found:
                print(f"    {t} <- {w}")
        oracle_check.compare(name, r, EXPECTED.get(name, {}), mismatches)
    return oracle_check.verdict(mismatches, check)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
