#!/usr/bin/env python3
"""Compare two lamina run folders for identical results.

A restructuring commit must not change what lamina computes (issue 20: the
default case's frames, history and summary byte-identical before and after,
less wall times). This script is that check. It compares every file of the
two folders:

- frames (.vtu, .pvd), maps and plots (.png) and any other file: byte for byte;
- history.csv and case.resolved.toml: byte for byte after dropping the one
  header line that names the lamina version (a commit changes its hash);
- summary.json: every key equal except the version and the timings
  (wall_seconds, particle_steps_per_second, phase_seconds, write and snapshot
  seconds, the last checkpoint's size, which carries the version string);
- checkpoints (.h5): every dataset and attribute equal except the version,
  the wall time and the embedded resolved case's version line.
- view.py: byte for byte less the line that names the run's folder;
- report.html: not compared (it is made of the files above, with the
  version and the wall time).

Usage:  scripts/same_results.py RUN_A RUN_B     exit 0 when the same, 1 if not.
        scripts/same_results.py --run OLD_LAMINA NEW_LAMINA [CASE]
            runs CASE (default cases/paper-coarse-600.toml) with both
            programs at 2 threads into temporary folders and compares them.
"""
import json
import os
import subprocess
import sys
import tempfile

# Summary keys that measure the host, not the physics.
TIMING_KEYS = {"version", "wall_seconds", "particle_steps_per_second",
               "phase_seconds", "write_seconds", "snapshot_seconds",
               "last_bytes"}


def drop_version_lines(text):
    return "\n".join(line for line in text.split("\n")
                     if not (line.startswith("#") and "lamina " in line))


def strip_timings(value):
    if isinstance(value, dict):
        return {k: strip_timings(v) for k, v in value.items()
                if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [strip_timings(v) for v in value]
    return value


def same_h5(path_a, path_b, report):
    import h5py  # only needed when the runs wrote checkpoints
    import numpy as np
    ok = True
    with h5py.File(path_a, "r") as a, h5py.File(path_b, "r") as b:
        names_a, names_b = [], []
        a.visit(names_a.append)
        b.visit(names_b.append)
        if sorted(names_a) != sorted(names_b):
            report(f"{path_a}: different datasets or groups")
            return False
        for name in ["/"] + names_a:
            oa, ob = a[name], b[name]
            if set(oa.attrs) != set(ob.attrs):
                report(f"{path_a}:{name}: different attributes")
                ok = False
                continue
            for key in oa.attrs:
                if key in ("version", "wall_seconds"):
                    continue
                if not np.array_equal(np.asarray(oa.attrs[key]),
                                      np.asarray(ob.attrs[key])):
                    report(f"{path_a}:{name}: attribute {key} differs")
                    ok = False
            if isinstance(oa, h5py.Dataset):
                va, vb = oa[()], ob[()]
                if name.strip("/") == "case":
                    va = drop_version_lines(bytes(va).decode())
                    vb = drop_version_lines(bytes(vb).decode())
                    same = va == vb
                else:
                    same = np.array_equal(va, vb)
                if not same:
                    report(f"{path_a}:{name}: dataset differs")
                    ok = False
    return ok


def same_file(path_a, path_b, report):
    base = os.path.basename(path_a)
    if base.endswith(".h5"):
        return same_h5(path_a, path_b, report)
    with open(path_a, "rb") as fa, open(path_b, "rb") as fb:
        da, db = fa.read(), fb.read()
    if base == "summary.json":
        if strip_timings(json.loads(da)) != strip_timings(json.loads(db)):
            report(f"{path_a}: summary differs beyond the timings")
            return False
        return True
    if base == "report.html":
        return True
    if base == "view.py":
        da, db = (b"\n".join(line for line in d.split(b"\n")
                             if not line.lstrip().startswith(b'"folder":'))
                  for d in (da, db))
    if base in ("history.csv", "case.resolved.toml"):
        da, db = drop_version_lines(da.decode()), drop_version_lines(db.decode())
    if da != db:
        report(f"{path_a}: differs from {path_b}")
        return False
    return True


def list_files(root):
    found = []
    for folder, _, files in os.walk(root):
        for name in files:
            found.append(os.path.relpath(os.path.join(folder, name), root))
    return sorted(found)


def compare(run_a, run_b):
    problems = []
    files_a, files_b = list_files(run_a), list_files(run_b)
    for only in sorted(set(files_a) ^ set(files_b)):
        problems.append(f"only in one run: {only}")
    for rel in sorted(set(files_a) & set(files_b)):
        same_file(os.path.join(run_a, rel), os.path.join(run_b, rel),
                  problems.append)
    for line in problems:
        print(line)
    print(f"{len(set(files_a) & set(files_b))} files compared, "
          f"{len(problems)} differences")
    return not problems


def main(argv):
    if len(argv) >= 3 and argv[0] == "--run":
        old, new = argv[1], argv[2]
        case = argv[3] if len(argv) > 3 else "cases/paper-coarse-600.toml"
        with tempfile.TemporaryDirectory() as tmp:
            outs = []
            for tag, program in (("old", old), ("new", new)):
                out = os.path.join(tmp, tag)
                subprocess.run([program, "run", case, "--out", out,
                                "--threads", "2", "--quiet"], check=True)
                outs.append(out)
            return 0 if compare(*outs) else 1
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    return 0 if compare(argv[0], argv[1]) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
