#!/usr/bin/env python3
"""Compares two commands.sh output trees file by file (see run.sh).

Byte for byte, except: JSON files (and JSON printed on stdout) are compared
without the keys that carry time or build identity (date, commit, timing_s,
wall_s, seconds, robot_steps_per_s); manifest.json without the entry of results.json (its
timings change its CRC); merged.json without manifest_crc32; report.md and
stdout without the wall-time lines; reproduce's framed stages.json by its
body: the numbers and the fingerprint without the build and the evolve
manifest's CRC, and the names of the files it sums (their CRCs follow the
dates inside them).  Prints every difference; exit 1 if any.
"""
import json
import os
import sys

VOLATILE = {"date", "commit", "timing_s", "wall_s", "seconds", "robot_steps_per_s"}


def scrub(v):
    if isinstance(v, dict):
        return {k: scrub(x) for k, x in v.items() if k not in VOLATILE and k != "manifest_crc32"}
    if isinstance(v, list):
        return [scrub(x) for x in v]
    return v


def norm(path, data):
    name = os.path.basename(path)
    if name == "stages.json":
        head, _, body = data.partition(b"\n")
        try:
            d = json.loads(body)
        except ValueError:
            return data
        fp = d.get("fingerprint", {})
        for k in ("gpuevo", "evolve_manifest_crc32", "moth_crc32"):
            fp.pop(k, None)
        d["files"] = sorted(d.get("files", {}))
        return json.dumps(scrub(d), sort_keys=True).encode()
    if name == "manifest.json":
        d = json.loads(data)
        d["files"].pop("results.json", None)
        d["files"].pop("merged.json", None)
        return json.dumps(d, sort_keys=True).encode()
    if name.endswith(".json"):
        try:
            return json.dumps(scrub(json.loads(data)), sort_keys=True).encode()
        except ValueError:
            return data
    if name == "report.md" or path.startswith("stdout/"):
        text = data.decode(errors="replace")
        try:
            return json.dumps(scrub(json.loads(text)), sort_keys=True).encode()
        except ValueError:
            pass
        lines = [l for l in text.splitlines() if not l.startswith("Wall time") and not l.startswith("time: ")]
        # several JSON documents printed one after another (reproduce's stages)
        return "\n".join(lines).encode()
    return data


def files(root):
    out = set()
    for d, _, fs in os.walk(root):
        for f in fs:
            rel = os.path.relpath(os.path.join(d, f), root)
            if rel.startswith("stderr/") or f.endswith(".lock"):
                continue
            out.add(rel)
    return out


def main(a, b, skip):
    fa, fb = files(a), files(b)
    bad = 0
    n = 0
    for rel in sorted(fa | fb):
        if any(rel.startswith(s) for s in skip):
            print(f"skipped: {rel}")
            continue
        n += 1
        if rel not in fa or rel not in fb:
            print(f"ONLY IN {'old' if rel in fa else 'new'}: {rel}")
            bad += 1
            continue
        da = open(os.path.join(a, rel), "rb").read()
        db = open(os.path.join(b, rel), "rb").read()
        if da == db:
            continue
        if norm(rel, da) != norm(rel, db):
            print(f"DIFFERS: {rel}")
            bad += 1
    print(f"{n} files compared, {bad} differences")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], sys.argv[3:]))
