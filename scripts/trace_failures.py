#!/usr/bin/env python3
"""Summarise the failed episodes of `hilorl eval --trace FILE`: their option sequences (repeats
collapsed, "approach(15) x2" = two 15-step volleys), the option acting when the episode ended,
and the final metrics, grouped by sequence, most frequent first.

Usage: scripts/trace_failures.py TRACE.json [--metric success] [--show N] [--predicates]
--predicates also prints, for each group's first episode, the predicates true at each decision.
"""
import argparse
import collections
import json
import statistics


def sequence(decisions):
    out = []
    for d in decisions:
        label = f"{d['option']}({d['steps']})"
        if out and out[-1][0] == label:
            out[-1][1] += 1
        else:
            out.append([label, 1])
    return " ".join(f"{l} x{n}" if n > 1 else l for l, n in out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trace")
    ap.add_argument("--metric", default="success", help="the success metric (default: success)")
    ap.add_argument("--show", type=int, default=12, help="groups to print")
    ap.add_argument("--predicates", action="store_true")
    a = ap.parse_args()
    with open(a.trace) as f:
        t = json.load(f)
    eps = t["episodes"]
    failed = [e for e in eps if e["metrics"][a.metric] < 0.5]
    print(f"{len(failed)} of {len(eps)} episodes failed ({100.0 * len(failed) / max(len(eps), 1):.1f} %)")
    if not failed:
        return
    ended = collections.Counter(e["decisions"][-1]["option"] for e in failed if e["decisions"])
    print("option acting at the end:", ", ".join(f"{k} {v}" for k, v in ended.most_common()))
    metrics = sorted(failed[0]["metrics"])
    print("final metrics of the failures (mean):",
          ", ".join(f"{m} {statistics.mean(e['metrics'][m] for e in failed):.3f}" for m in metrics))
    groups = collections.defaultdict(list)
    for e in failed:
        groups[sequence(e["decisions"])].append(e)
    print(f"{len(groups)} distinct sequences; the most frequent:")
    for seq, g in sorted(groups.items(), key=lambda kv: -len(kv[1]))[: a.show]:
        d = statistics.mean(e["metrics"].get("distance", float("nan")) for e in g)
        print(f"  {len(g):4d}  {seq}   [distance {d:.3f}, seeds {', '.join(str(e['seed']) for e in g[:3])}]")
        if a.predicates:
            texts = [p["text"] for p in t["predicates"]]
            for d_ in g[0]["decisions"]:
                print(f"          {d_['option']:>9}: " + "; ".join(texts[i] for i in d_["true"]))
    succ = [e for e in eps if e["metrics"][a.metric] >= 0.5]
    if succ:
        common = collections.Counter(sequence(e["decisions"]) for e in succ).most_common(3)
        print("the most frequent successful sequences:")
        for seq, n in common:
            print(f"  {n:4d}  {seq}")


if __name__ == "__main__":
    main()
