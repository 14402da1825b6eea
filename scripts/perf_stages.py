#!/usr/bin/env python3
"""Shares of one function's perf samples by the inlined stage they fall in.

The tile function inlines the whole pipeline of a tile (coverage, depth test, pack,
shading), so `perf report` gives it one line. This splits its samples by inline chain:
each sampled address's chain of inlined functions comes from addr2line -i, and a sample
counts for the innermost function of its chain that is one of --stages (every function
of the chain when --stages is not given: then the innermost one).

    cmake -S . -B /tmp/bg -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS=-g
    ninja -C /tmp/bg apps/crosshatch
    perf record -F 20000 -o /tmp/p.data /tmp/bg/apps/crosshatch bench torus:250x200 \
        --filter toon --size 1920x1080 --threads 1 --frames 40
    scripts/perf_stages.py /tmp/p.data /tmp/bg/apps/crosshatch 'raster_tile_avx512<xh::Toon, false>' \
        --stages small_coverage,early_depth_test,early_depth_test_block,store,new_slot --lines 20

These machines have no hardware counters: the samples are timer samples, which often land
just after the instruction that stalled.
"""
import argparse
import collections
import re
import subprocess
import sys


def short_name(fn):
    """The unqualified name of a demangled function, without template arguments."""
    t = fn.replace("(anonymous namespace)", "anon")
    while True:
        u = re.sub(r"<[^<>]*>", "", t)
        if u == t:
            break
        t = u
    t = re.sub(r"\(.*", "", t)
    return t.split("::")[-1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("data", help="perf.data of a run of BINARY")
    ap.add_argument("binary", help="the binary, built with -g")
    ap.add_argument("symbol", help="part of the demangled name of the function to split")
    ap.add_argument("--stages", default="", help="comma-separated function names that count as stages")
    ap.add_argument("--lines", type=int, default=0, help="also list the N hottest innermost source lines")
    a = ap.parse_args()

    script = subprocess.run(["perf", "script", "-F", "ip,sym,symoff", "-i", a.data],
                            capture_output=True, text=True, check=True).stdout
    offsets = collections.Counter()
    total = 0
    name = None
    for line in script.splitlines():
        m = re.match(r"\s*[0-9a-f]+ (.*)\+0x([0-9a-f]+)$", line)
        if not m:
            continue
        total += 1
        if a.symbol in m.group(1):
            name = m.group(1)
            offsets[int(m.group(2), 16)] += 1
    if not offsets:
        sys.exit(f"perf_stages: no samples of a function named like '{a.symbol}' in {a.data}")

    base = None
    # nm -C names a template instance with its return type and parameters, perf without.
    for line in subprocess.run(["nm", "-C", a.binary], capture_output=True, text=True, check=True).stdout.splitlines():
        parts = line.split(" ", 2)
        if len(parts) == 3 and parts[0] and (parts[2] == name or (" " + name + "(") in (" " + parts[2])):
            base = int(parts[0], 16)
            break
    if base is None:
        sys.exit(f"perf_stages: '{name}' is not in the symbols of {a.binary}")

    order = sorted(offsets)
    out = subprocess.run(["addr2line", "-a", "-i", "-f", "-C", "-e", a.binary],
                         input="\n".join(hex(base + o) for o in order), capture_output=True, text=True,
                         check=True).stdout.splitlines()
    chains = {}  # offset -> [(function, file:line)], innermost first
    cur = None
    i = 0
    while i < len(out):
        if out[i].startswith("0x"):
            cur = int(out[i], 16) - base
            chains[cur] = []
            i += 1
            continue
        chains[cur].append((out[i], out[i + 1] if i + 1 < len(out) else ""))
        i += 2

    stages = set(s for s in a.stages.split(",") if s)
    shares = collections.Counter()
    lines = collections.Counter()
    for o in order:
        chain = chains.get(o, [])
        stage = next((short_name(f) for f, _ in chain if not stages or short_name(f) in stages), None)
        if stage is None:
            stage = short_name(chain[-1][0]) if chain else "?"
        shares[stage] += offsets[o]
        if chain:
            lines[(short_name(chain[0][0]), chain[0][1].split("/")[-1])] += offsets[o]
    n = sum(offsets.values())
    print(f"{name}: {n} of {total} samples ({100 * n / total:.1f}%)")
    for stage, k in shares.most_common():
        print(f"{100 * k / n:6.1f}%  {stage}")
    if a.lines:
        print("hottest innermost lines:")
        for (fn, loc), k in lines.most_common(a.lines):
            print(f"{100 * k / n:6.1f}%  {fn}  {loc}")


if __name__ == "__main__":
    main()
