#!/usr/bin/env python3
"""Medians of the target timeline per planner, from sage-eval's goal traces.

usage: tools/eval/t1st_stages.py PICTURES_DIR [--threshold 1.0]

Reads every <mission>_trace.json in PICTURES_DIR (sage-eval writes them next to the
pictures) and prints, per planner, over the missions with a target not within reach at the
start: the censored T_1st (a mission that never reaches counts its duration), the first
sight of a target, first sight -> in memory -> offered -> chosen -> reached, first sight ->
reached, and how many missions never reach / never get a target offered. The per-mission
explanation is sage-eval's <mission>_trace.md and <out>_t1st.md (docs/simulator.md).
"""
import argparse
import collections
import glob
import json
import os
import statistics
import sys


def first(targets, key):
    values = [t[key] for t in targets if t.get(key) is not None]
    return min(values) if values else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("pictures", help="sage-eval's <out>_pictures directory")
    ap.add_argument("--threshold", default="1.0", choices=["1.0", "1.5"],
                    help="reach threshold in m (default 1.0)")
    a = ap.parse_args()
    files = sorted(glob.glob(os.path.join(a.pictures, "*_trace.json")))
    if not files:
        sys.exit(f"no *_trace.json in {a.pictures}")
    k = 0 if a.threshold == "1.0" else 1
    rows = collections.defaultdict(list)
    for f in files:
        try:
            traces = json.load(open(f))["traces"]
        except (OSError, ValueError, KeyError) as e:
            print(f"skipping {f}: {e}", file=sys.stderr)
            continue
        for t in traces:
            th = t["thresholds"][k]
            if not t["targets"] or th["within_at_start"]:
                continue
            t1 = th["t_first_s"]
            rows[t["planner"]].append({
                "T": t1 if t1 is not None else t["duration_s"], "reached": t1 is not None,
                "vis": first(t["targets"], "first_visible_s"),
                "mem": first(t["targets"], "first_in_memory_s"),
                "off": first(t["targets"], "first_candidate_s"),
                "goal": first(t["targets"], "first_goal_s")})

    def med(values):
        values = [v for v in values if v is not None]
        return f"{statistics.median(values):6.1f} ({len(values)})" if values else "    --"

    def diff(r, a_key, b_key, need_reach=False):
        if r[a_key] is None or r[b_key] is None or (need_reach and not r["reached"]):
            return None
        return r[b_key] - r[a_key]

    print(f"threshold {a.threshold} m; medians (missions)")
    print("| planner | missions | T_1st cens. | first sight | sight -> memory | memory -> offered "
          "| offered -> chosen | chosen -> reached | sight -> reached | never reached | "
          "never offered |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for planner, rs in sorted(rows.items()):
        for r in rs:
            r["reach"] = r["T"] if r["reached"] else None
        print(f"| {planner} | {len(rs)} | {med([r['T'] for r in rs])} | {med([r['vis'] for r in rs])} "
              f"| {med([diff(r, 'vis', 'mem') for r in rs])} | {med([diff(r, 'mem', 'off') for r in rs])} "
              f"| {med([diff(r, 'off', 'goal') for r in rs])} "
              f"| {med([diff(r, 'goal', 'reach', True) for r in rs])} "
              f"| {med([diff(r, 'vis', 'reach', True) for r in rs])} "
              f"| {sum(not r['reached'] for r in rs)} | {sum(r['off'] is None for r in rs)} |")


if __name__ == "__main__":
    main()
