#!/usr/bin/env python3
"""Where two threads wait for each other: a diagnostic over a perf timeline.

Reads `perf script -F tid,time,ip,sym,dso` of a two-thread run and, for
each sample in which one thread is in libgomp (waiting at a barrier or for
work), finds what the other thread was doing at that moment (its nearest
sample in time). The share of each loop's busy samples that the other
thread spent waiting on it is that loop's idle share: a serial section shows
as the other thread's waiting while this one runs it, a loop's tail as
waiting while the other finishes its last chunk.

    perf record -F 999 -o run.data ./build/lamina bench --case paper --steps 100 --threads 2
    perf script -i run.data -F tid,time,ip,sym,dso | python3 bench/thread_idle.py

The first 15 % of the samples (the set-up) are left out (--skip).
"""
import argparse
import bisect
import collections
import sys

LOOPS = (("force_impl", "forces"), ("gradient_impl", "gradient"), ("build_neighbour_lists", "neighbours"))


def loop_of(symbol):
    for key, name in LOOPS:
        if key in symbol:
            return name
    return "other"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--skip", type=float, default=0.15, help="share of the timeline to leave out at its start")
    parser.add_argument("--top", type=int, default=12, help="functions to list that the other thread waited on")
    args = parser.parse_args()

    samples = collections.defaultdict(list)  # tid -> [(time, symbol)]
    for line in sys.stdin:
        fields = line.split(None, 3)
        if len(fields) < 3:
            continue
        try:
            tid, time = int(fields[0]), float(fields[1].rstrip(":"))
        except ValueError:
            continue
        samples[tid].append((time, fields[3].strip() if len(fields) > 3 else fields[2]))
    if len(samples) != 2:
        sys.exit(f"thread_idle.py: expected the samples of 2 threads, found {len(samples)}")
    (ta, a), (tb, b) = sorted(samples.items())
    start_all = min(a[0][0], b[0][0])
    end_all = max(a[-1][0], b[-1][0])
    start = start_all + args.skip * (end_all - start_all)

    waited = collections.Counter()   # loop -> samples the other thread waited while this one was in it
    busy = collections.Counter()     # loop -> samples spent in it
    on = collections.Counter()       # function -> samples the other thread waited on it
    total = 0
    for mine, other in ((a, b), (b, a)):
        times = [t for t, _ in other]
        for t, symbol in mine:
            if t < start:
                continue
            total += 1
            if "libgomp" not in symbol:
                busy[loop_of(symbol)] += 1
                continue
            k = bisect.bisect_left(times, t)
            nearest = min((j for j in (k - 1, k) if 0 <= j < len(other)), key=lambda j: abs(times[j] - t))
            what = other[nearest][1]
            waited[loop_of(what)] += 1
            on[what.split(" (")[0][:90]] += 1
    print(f"threads {ta} and {tb}: {total} samples, {sum(waited.values())} of them waiting "
          f"({100.0 * sum(waited.values()) / max(total, 1):.1f} %)")
    for name in ("forces", "gradient", "neighbours", "other"):
        print(f"  {name:10s} {waited[name]:6d} samples waited on {busy[name]:6d} busy "
              f"({100.0 * waited[name] / max(busy[name], 1):.1f} %)")
    print("waited on, by function:")
    for what, count in on.most_common(args.top):
        print(f"  {count:6d}  {what}")


if __name__ == "__main__":
    main()
