#!/usr/bin/env python3
"""Compares two folders of armbench JSON documents (results, traces, leaderboards) figure by
figure: the tool for showing that a refactor changed no figure.

    scripts/compare-results.py OLD_DIR NEW_DIR [--ignore PATH ...]

Every file of OLD_DIR must have a namesake in NEW_DIR whose content is the same, except the
fields named with --ignore (dotted paths from the document's root, e.g. `entry.manifest_sha256`;
`schema` and `judge_version` are always ignored, since they change with every schema or crate
version). Numbers are compared as the text serde_json printed, which is the shortest
round-trip form of the f64: equal text means equal bits. Exits 1 if any file differs.
"""
import argparse
import json
import os
import sys


def strip(doc, ignored, path=()):
    if isinstance(doc, dict):
        return {k: strip(v, ignored, path + (k,)) for k, v in doc.items() if ".".join(path + (k,)) not in ignored}
    if isinstance(doc, list):
        return [strip(v, ignored, path) for v in doc]
    return doc


def first_difference(a, b, path=""):
    if type(a) is not type(b):
        return path or "/", a, b
    if isinstance(a, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return f"{path}/{k}", a.get(k, "<missing>"), b.get(k, "<missing>")
            d = first_difference(a[k], b[k], f"{path}/{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{path} (length)", len(a), len(b)
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{path}/{i}")
            if d:
                return d
        return None
    return None if a == b else (path or "/", a, b)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("old_dir")
    parser.add_argument("new_dir")
    parser.add_argument("--ignore", action="append", default=[], metavar="PATH")
    args = parser.parse_args()
    ignored = {"schema", "judge_version", *args.ignore}
    load = lambda p: json.load(open(p), parse_float=str)
    differ = 0
    names = sorted(n for n in os.listdir(args.old_dir) if n.endswith(".json"))
    for name in names:
        new_path = os.path.join(args.new_dir, name)
        if not os.path.exists(new_path):
            print(f"MISSING    {name}")
            differ += 1
            continue
        a = strip(load(os.path.join(args.old_dir, name)), ignored)
        b = strip(load(new_path), ignored)
        d = first_difference(a, b)
        print(f"{'same' if d is None else 'DIFFERENT':<10} {name}")
        if d:
            differ += 1
            where, x, y = d
            print(f"           first at {where}: {json.dumps(x)[:120]} -> {json.dumps(y)[:120]}")
    print(f"{len(names) - differ} of {len(names)} documents the same")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
