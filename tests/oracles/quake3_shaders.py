#!/usr/bin/env python3
"""Independent oracle for tests/io/quake3_shader_level_test.cpp: shader scripts and surface kinds.

Reads OpenArena's .pk3 archives with zipfile only (no code shared with src/io/q3_shader.cpp or
src/io/quake3.cpp) and prints: the shader scripts and the distinct shader names they define, and
per map the texture names its drawn faces use (types 1 polygon, 2 patch, 3 mesh), how many are
resolved (a shader defines the name, or NAME.tga / NAME.jpg is an image, quake3_counts.py's
test) and missing (neither), and the drawn faces by kind.

Rules mirrored from the C++ reader, stated here so the two can be compared:
  * Scripts are the entries scripts/NAME.shader (no deeper folder) of every .pk3 in the folder,
    the map's archive first, then the others sorted by path; in an archive, those named by its
    scripts/shaderlist.txt first in that order, the rest sorted. The first definition of a
    (lower-cased) name wins.
  * Text: // and /* */ comments, "quoted" tokens, { and } always tokens of their own. A shader is
    a name and a { } block; blocks inside it are stages; a block inside a stage, or a block not
    closed by the end of the file, drops the shader.
  * Kinds, in this order: nodraw (surfaceparm nodraw or fog, or no stage and not sky; without a
    shader: surface flag 0x80 or a textures/common/ invisible name), sky (surfaceparm sky;
    without a shader: surface flag 0x4), blended (the first stage has a blendFunc other than
    GL_ONE GL_ZERO), else opaque.

Usage: quake3_shaders.py [DATA_ROOT] [--check]; exit codes as quake3_counts.py's.
"""

import os
import struct
import sys

import oracle_check
from quake3_counts import Archives, image_size, DEFAULT_ROOT, BASEOA, MAP_ARCHIVE

MAPS = ["oa_dm1", "ctf_inyard", "oa_spirit3", "oa_dm4"]
INVISIBLE = {"caulk", "clip", "trigger", "hint", "skip", "nodraw", "nodrawnonsolid", "botclip",
             "weapclip", "areaportal", "clusterportal", "donotenter", "fullclip", "origin"}

# The numbers the C++ test asserts, written once.
EXPECTED = {
    "all": {"shader scripts": 57, "shaders defined": 1387},
    "oa_dm1": {"texture names used": 31, "textures resolved": 31, "textures missing": 0,
               "opaque faces": 841, "blended faces": 49, "sky faces": 0, "nodraw faces": 2},
    "ctf_inyard": {"texture names used": 55, "textures resolved": 55, "textures missing": 0,
                   "opaque faces": 4774, "blended faces": 89, "sky faces": 9, "nodraw faces": 4},
    "oa_spirit3": {"texture names used": 48, "textures resolved": 45, "textures missing": 3,
                   "opaque faces": 3053, "blended faces": 79, "sky faces": 11, "nodraw faces": 4},
    "oa_dm4": {"texture names used": 24, "textures resolved": 24, "textures missing": 0,
               "opaque faces": 1031, "blended faces": 5, "sky faces": 2, "nodraw faces": 0},
}


def tokens(text):
    """(token, quoted) pairs of a script."""
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if c <= " ":
            i += 1
        elif text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            i = n if j < 0 else j + 2
        elif c in "{}":
            yield c, False
            i += 1
        elif c == '"':
            j = i + 1
            while j < n and text[j] not in '"\n':
                j += 1
            yield text[i + 1:j], True
            i = j + 1 if j < n and text[j] == '"' else j
        else:
            j = i
            while j < n and text[j] > " " and text[j] not in '{}"' and not (
                    text.startswith("//", j) or text.startswith("/*", j)):
                j += 1
            yield text[i:j], False
            i = j


def parse_script(text):
    """{name: shader} for one script; a shader is {"parms": set, "stages": [[tokens]]}."""
    out = []
    toks = list(tokens(text))
    i = 0

    def brace(k, b):
        return k < len(toks) and toks[k] == (b, False)

    while i < len(toks):
        if brace(i, "{"):  # a nameless block: skip it
            depth, i = 1, i + 1
            while i < len(toks) and depth:
                depth += brace(i, "{") - brace(i, "}")
                i += 1
            continue
        if brace(i, "}"):
            i += 1
            continue
        name = toks[i][0].lower()
        if not brace(i + 1, "{"):
            i += 1
            continue
        i += 2
        body, stages, ok, cur = [], [], True, None
        depth = 1
        while i < len(toks):
            t = toks[i]
            i += 1
            if t == ("{", False):
                depth += 1
                if depth == 2:
                    cur = []
                elif depth == 3:
                    ok = False
            elif t == ("}", False):
                depth -= 1
                if depth == 1 and cur is not None:
                    stages.append(cur)
                    cur = None
                if depth == 0:
                    break
            elif depth == 1:
                body.append(t[0])
            elif depth == 2:
                cur.append(t[0])
        if depth != 0:
            ok = False
        if ok:
            out.append((name, body, stages[:8]))
    return out


def shader_kind_facts(body, stages):
    low = [b.lower() for b in body]
    parms = {low[k + 1] for k in range(len(low) - 1) if low[k] == "surfaceparm"}
    blended = False
    if stages:
        s = [x.lower() for x in stages[0]]
        for k in range(len(s) - 1):
            if s[k] == "blendfunc":
                a = s[k + 1]
                b = s[k + 2] if k + 2 < len(s) else ""
                if a in ("add", "filter", "blend"):
                    blended = True
                elif not (a == "gl_one" and b == "gl_zero"):
                    blended = a.startswith("gl_") and b.startswith("gl_")
    return parms, blended


def load_shaders(archives):
    defined, scripts = {}, 0
    for a in archives:
        names = [i.filename for i in a.zip.infolist()
                 if i.filename.lower().startswith("scripts/") and
                 i.filename.lower().endswith(".shader") and i.filename.count("/") == 1]
        names.sort()
        order = []
        listed = a.read("scripts/shaderlist.txt")
        if listed:
            for t, _ in tokens(listed.decode("latin-1")):
                want = f"scripts/{t.lower()}.shader"
                for n in names:
                    if n.lower() == want:
                        order.append(n)
                        names.remove(n)
                        break
        for n in order + names:
            scripts += 1
            for name, body, stages in parse_script(a.zip.read(n).decode("latin-1")):
                defined.setdefault(name, (body, stages))
    return defined, scripts


def count_map(baseoa, archives, defined, name):
    bsp = archives[0].read(f"maps/{name}.bsp")
    lumps = [struct.unpack_from("<ii", bsp, 8 + 8 * i) for i in range(17)]
    texOff, texLen = lumps[1]
    tex = []
    for i in range(texLen // 72):
        raw = bsp[texOff + 72 * i:texOff + 72 * i + 72]
        tex.append((raw[:64].split(b"\0")[0].decode("latin-1"), struct.unpack_from("<i", raw, 64)[0]))
    fOff, fLen = lumps[13]
    kinds = {"opaque faces": 0, "blended faces": 0, "sky faces": 0, "nodraw faces": 0}
    used = set()
    for fi in range(fLen // 104):
        t, _e, ftype = struct.unpack_from("<3i", bsp, fOff + 104 * fi)
        if ftype not in (1, 2, 3):
            continue
        used.add(t)
        tname, flags = tex[t]
        low = tname.lower()
        sh = defined.get(low)
        if sh is None:
            common = low.startswith("textures/common/") and low[16:] in INVISIBLE
            nodraw, sky, blended = common or bool(flags & 0x80), bool(flags & 0x4), False
        else:
            parms, blended = shader_kind_facts(*sh)
            sky = "sky" in parms
            nodraw = "nodraw" in parms or "fog" in parms or (not sh[1] and not sky)
        kind = ("nodraw" if nodraw else "sky" if sky else "blended" if blended else "opaque")
        kinds[kind + " faces"] += 1
    resolved = missing = 0
    for t in used:
        low = tex[t][0].lower()
        ok = low in defined
        for ext in (".tga", ".jpg"):
            for a in archives:
                if ok:
                    break
                data = a.read(tex[t][0] + ext)
                ok = bool(data) and image_size(tex[t][0] + ext, data) is not None
        resolved += ok
        missing += not ok
    r = {"texture names used": len(used), "textures resolved": resolved,
         "textures missing": missing}
    r.update(kinds)
    return r


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    check = "--check" in argv
    baseoa = os.path.join(args[0] if args else DEFAULT_ROOT, BASEOA)
    if not os.path.exists(os.path.join(baseoa, MAP_ARCHIVE)):
        print(f"no {MAP_ARCHIVE} under {baseoa}: run scripts/fetch-data", file=sys.stderr)
        return 77
    siblings = sorted(os.path.join(baseoa, f) for f in os.listdir(baseoa)
                      if f.lower().endswith(".pk3") and f != MAP_ARCHIVE)
    archives = [Archives(os.path.join(baseoa, MAP_ARCHIVE))] + [Archives(p) for p in siblings]
    defined, scripts = load_shaders(archives)
    mismatches = []
    allr = {"shader scripts": scripts, "shaders defined": len(defined)}
    results = {"all": allr}
    for name in MAPS:
        results[name] = count_map(baseoa, archives, defined, name)
    for name, r in results.items():
        print(f"== {name}")
        for k, v in r.items():
            want = EXPECTED.get(name, {}).get(k)
            mark = "" if want is None else ("  ok" if want == v else f"  MISMATCH: expected {want}")
            print(f"  {k:24} {v:>8}{mark}")
        oracle_check.compare(name, r, EXPECTED.get(name, {}), mismatches)
    return oracle_check.verdict(mismatches, check)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
