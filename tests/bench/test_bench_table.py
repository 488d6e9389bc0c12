#!/usr/bin/env python3
"""bench/bench_table.py on a small synthetic Google Benchmark JSON file whose
ratios are known: the row ratios, the median aggregate chosen over the
repetitions, frames sizes shown once, and the one-sample ns per call (iteration
time / calls_per_iteration)."""
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "bench", "bench_table.py")


def run(name, gbps, cpu_ns=100.0, aggregate=None, **extra):
    r = {"name": name + (f"_{aggregate}" if aggregate else ""), "run_name": name,
         "run_type": "aggregate" if aggregate else "iteration", "cpu_time": cpu_ns,
         "real_time": cpu_ns, "time_unit": "ns", "bytes_per_second": gbps * 1e9, "label": "avx512"}
    if aggregate:
        r["aggregate_name"] = aggregate
    r.update(extra)
    return r


class BenchTable(unittest.TestCase):
    def table(self, benchmarks):
        doc = {"context": {"date": "2026-12-14", "num_cpus": 2, "library_build_type": "release"},
               "benchmarks": benchmarks}
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(doc, f)
        try:
            out = subprocess.run([sys.executable, SCRIPT, f.name, "--machine", "test box"],
                                 check=True, capture_output=True, text=True).stdout
        finally:
            os.unlink(f.name)
        return out.splitlines()

    def test_ratios_medians_and_one_sample(self):
        b = [run("frames/float/s17/n1/peer", 2.0, samples=17), run("aos/double/s1/n16/memcpy", 40.0), run("aos/double/s1/n16/scalar", 10.0),
             run("aos/double/s1/n16/inline", 12.5), run("aos/double/s1/n16/peer", 5.0),
             # repetitions: the median (25) is used, not the first (99) or the mean
             run("aos/double/s1/n16/applier", 99.0), run("aos/double/s1/n16/applier", 25.0, aggregate="median"),
             run("aos/double/s1/n16/applier", 50.0, aggregate="mean"),
             # frames n1 and n16 are both one frame of 17: shown once
             run("frames/float/s17/n1/scalar", 2.0, samples=17), run("frames/float/s17/n1/applier", 3.0, samples=17),
             run("frames/float/s17/n16/scalar", 2.0, samples=17), run("frames/float/s17/n16/applier", 3.0, samples=17),
             run("one/double/s1/n1/peer", 1.0, cpu_ns=512.0, calls_per_iteration=256),
             run("one/double/s1/n1/inline", 1.0, cpu_ns=384.0, calls_per_iteration=256),
             run("one/double/s1/n1/inline_mem", 1.0, cpu_ns=640.0, calls_per_iteration=256),
             # out of cache: the ordinary-store and AVX2 streaming columns
             run("aos/double/s1/n10000000/memcpy", 24.0), run("aos/double/s1/n10000000/applier", 23.0),
             run("aos/double/s1/n10000000/applier_nt_off", 19.0),
             run("aos/double/s1/n10000000/applier_nt_on", 18.0),
             run("aos/double/s1/n10000000/copy_nt", 20.0),
             run("one/double/s1/n1/applier", 1.0, cpu_ns=768.0, calls_per_iteration=256)]
        lines = self.table(b)
        self.assertTrue(lines[0].startswith("Machine: test box"))
        aos = [l for l in lines if l.startswith("| aos | double | 1 | 16 |")]
        self.assertEqual(len(aos), 1)
        cells = [c.strip() for c in aos[0].strip("|").split("|")]
        # memcpy scalar inline peer applier ÷memcpy ÷inline ÷scalar ÷peer
        self.assertEqual(cells[4:13],
                         ["40.00", "10.00", "12.50", "5.00", "25.00", "0.62", "2.00", "2.50", "5.00"])
        frames = [l for l in lines if l.startswith("| frames | float | 17 | 17 |")]
        self.assertEqual(len(frames), 1)
        self.assertIn("| 1.50 |", frames[0])
        # rows in registration order (double before float, aos before frames) whatever the run's order
        self.assertLess(lines.index(aos[0]), lines.index(frames[0]))
        one = [l for l in lines if l.startswith("| StreamApplier::apply, double")]
        self.assertEqual(len(one), 1)
        cells = [c.strip() for c in one[0].strip("|").split("|")]
        # ns per call 768/256, inline 384/256, in memory 640/256, peer 512/256; time ratios
        self.assertEqual(cells[1:8], ["3.00", "1.50", "2.50", "2.00", "2.00", "1.20", "1.50"])
        big = [l for l in lines if l.startswith("| aos | double | 1 | 10000000 |")]
        self.assertEqual(len(big), 1)
        cells = [c.strip() for c in big[0].strip("|").split("|")]
        # applier 23 / memcpy 24; then ordinary stores 19, AVX2 streaming 18, the
        # layout's streaming copy 20 and applier / copy 1.15
        self.assertEqual(cells[9], "0.96")
        self.assertEqual(cells[13:17], ["19.00", "18.00", "20.00", "1.15"])


if __name__ == "__main__":
    unittest.main()
