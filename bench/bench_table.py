#!/usr/bin/env python3
"""Turns Google Benchmark JSON output of bench_stream into a Markdown table.

Usage:
  bench_stream --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true \
      --benchmark_report_aggregates_only=true --benchmark_format=json > stream.json
  bench/bench_table.py stream.json [--machine "AMD EPYC ..., 2 cores"] > table.md

Benchmark names are <layout>/<precision>/s<sensors>/n<samples>/<variant> with
variant memcpy, copy_nt, scalar, inline, peer, applier, applier_nt_off or applier_nt_on (see
bench/bench_stream.cpp). Each row shows one layout/precision/sensors/size, the throughput of
every variant (input bytes per second) and the applier's ratio to each baseline of the same
row. Rows named one/<precision>/s1/n1/{inline,inline_mem,peer,applier} give the time of one
single-sample call (iteration time / calls_per_iteration).
With --benchmark_repetitions the median aggregate is used. Python 3 stdlib only.
"""
import argparse
import json
import sys

VARIANTS = ["memcpy", "copy_nt", "scalar", "inline", "peer", "applier", "applier_nt_off", "applier_nt_on"]


def load(path):
    with (sys.stdin if path == "-" else open(path, encoding="utf-8")) as f:
        return json.load(f)


def pick_runs(benchmarks):
    """name -> run; the median aggregate when repetitions were made."""
    runs, medians = {}, {}
    for b in benchmarks:
        if b.get("error_occurred"):
            continue
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                medians[b["run_name"]] = b
            continue
        runs.setdefault(b.get("run_name", b["name"]), b)
    runs.update(medians)
    return runs


def seconds(run):
    """CPU time per iteration, as the bytes_per_second rates use."""
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[run.get("time_unit", "ns")]
    return run["cpu_time"] * scale


def gbps(run):
    return run["bytes_per_second"] / 1e9 if run and "bytes_per_second" in run else None


def fmt(x, digits=2):
    return "–" if x is None else f"{x:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", help="Google Benchmark JSON file ('-' for stdin)")
    ap.add_argument("--machine", default="", help="machine description printed above the table")
    args = ap.parse_args()
    doc = load(args.json)
    runs = pick_runs(doc.get("benchmarks", []))

    rows, order, singles = {}, [], {}
    for name, run in runs.items():
        # Drop the suffixes Google Benchmark appends (min_time:1.000, real_time, ...).
        parts = [p for p in name.split("/") if ":" not in p and p != "real_time"]
        if len(parts) != 5:
            continue
        key, variant = tuple(parts[:4]), parts[4]
        if parts[0] == "one":
            # ns per call: iteration time over the calls made per iteration.
            calls = float(run.get("calls_per_iteration", 1))
            singles.setdefault(parts[1], {})[variant] = (seconds(run) * 1e9 / calls, run.get("label", ""))
            continue
        if key not in rows:
            rows[key] = {}
            order.append(key)
        rows[key][variant] = run

    ctx = doc.get("context", {})
    out = []
    machine = args.machine or f"{ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz"
    caches = ", ".join(
        f"L{c['level']} {c['type'].lower()} {c['size'] // 1024} KiB" for c in ctx.get("caches", [])
    )
    out.append(f"Machine: {machine}" + (f" ({caches})" if caches else ""))
    out.append(f"Run {ctx.get('date', '?')} (Google Benchmark library built as {ctx.get('library_build_type', '?')})")
    out.append("")
    out.append("Throughput in GB/s of input bytes (3 × samples × sizeof(T)); ratios are applier ÷ baseline of the same row.")
    out.append("")
    out.append("| layout | type | sensors | samples | memcpy | scalar S(x−b) | inline S x − c | peer per-sample call | applier | ÷ memcpy | ÷ inline | ÷ scalar | ÷ peer | applier, ordinary stores | AVX2 kernel, streaming stores | layout's copy, streaming stores | ÷ layout's copy | kernel |")
    out.append("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    shown = set()
    # Registration order (precision, layout, size), whatever order the run took.
    rank = lambda seq, v: seq.index(v) if v in seq else len(seq)
    order.sort(key=lambda k: (rank(["double", "float"], k[1]), rank(["aos", "soa", "frames"], k[0]),
                              int(k[3][1:]) if k[3][1:].isdigit() else 0))
    for key in order:
        r = rows[key]
        layout, prec, sensors, n = key
        g = {v: gbps(r.get(v)) for v in VARIANTS}
        samples = r.get("applier", r.get("memcpy", {})).get("samples", n[1:])
        # Frames round the size up to whole frames: n1 and n16 are both one frame of 17.
        if (layout, prec, sensors, int(float(samples))) in shown:
            continue
        shown.add((layout, prec, sensors, int(float(samples))))
        ratio = lambda base: None if g["applier"] is None or not g[base] else g["applier"] / g[base]
        label = r.get("applier", {}).get("label", "")
        out.append(
            f"| {layout} | {prec} | {sensors[1:]} | {int(float(samples))} | {fmt(g['memcpy'])} | {fmt(g['scalar'])} | "
            f"{fmt(g['inline'])} | {fmt(g['peer'])} | {fmt(g['applier'])} | {fmt(ratio('memcpy'))} | "
            f"{fmt(ratio('inline'))} | {fmt(ratio('scalar'))} | {fmt(ratio('peer'))} | {fmt(g['applier_nt_off'])} | {fmt(g['applier_nt_on'])} | "
            f"{fmt(g['copy_nt'])} | {fmt(ratio('copy_nt'))} | {label} |"
        )
    if singles:
        out.append("")
        out.append("| one-sample call | ns per call (CPU time) | inline S x − c, ns | inline, calibration in memory, ns | peer per-sample call, ns | time ÷ inline | time ÷ inline in memory | time ÷ peer | kernel |")
        out.append("|---|---:|---:|---:|---:|---:|---:|---:|---|")
        for prec, v in sorted(singles.items(), key=lambda kv: rank(["double", "float"], kv[0])):
            if "applier" not in v:
                continue
            ns, label = v["applier"]
            pns = v["peer"][0] if "peer" in v else None
            ins = v["inline"][0] if "inline" in v else None
            mns = v["inline_mem"][0] if "inline_mem" in v else None
            per = lambda base: None if base is None else ns / base
            out.append(
                f"| StreamApplier::apply, {prec} | {ns:.2f} | {fmt(ins)} | {fmt(mns)} | {fmt(pns)} | "
                f"{fmt(per(ins))} | {fmt(per(mns))} | {fmt(per(pns))} | {label} |"
            )
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
