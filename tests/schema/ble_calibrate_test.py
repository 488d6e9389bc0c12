#!/usr/bin/env python3
"""cmake/schema/ble-calibrate.schema.json: a real `imucal-ble calibrate --json` result (a
simulated gram-schmidt session, `imucal simulate`, written as COBS frames to a
pseudo-terminal pair) validates; one planted violation of each kind is caught.
Usage: ble_calibrate_test.py IMUCAL_BLE IMUCAL WORKDIR"""
import copy
import csv
import json
import os
import subprocess
import sys
import threading
import time
import tty

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "ble"))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import testlib  # noqa: E402
import validate  # noqa: E402
from imucal_packets import FLAG_START, HEADER, SAMPLE, serial_frame  # noqa: E402

exe, imucal, work = (os.path.abspath(a) for a in sys.argv[1:4])
testlib.fresh_workdir(work)
schemas = validate.Schemas(validate.DEFAULT_DIR)
checks = testlib.Checks(detail_lines=20)
report = checks.report




def frames(path):
    """The simulated recording (counts) as serial frames of 10 samples."""
    rows = list(csv.DictReader(open(path)))
    out = []
    for k in range(0, len(rows), 10):
        chunk = rows[k:k + 10]
        pk = HEADER.pack(1, FLAG_START if k == 0 else 0, (k // 10) & 0xFFFF, 0, 0, len(chunk), 0)
        for r in chunk:
            v = [int(round(float(r[c]))) for c in ("ax", "ay", "az", "gx", "gy", "gz")]
            pk += SAMPLE.pack((1_000_000 + int(round(float(r["t"]) * 1e6))) & 0xFFFFFFFF, *v,
                              -1200)
        out.append(serial_frame(pk))
    return out


subprocess.run([imucal, "simulate", "--procedure", "sequence", "--seed", "3", "--rate", "100",
                "--pose", "+x:4:2", "--pose", "+y:4:2", "--pose", "+z:4:2", "--output", "gs.csv"],
               check=True, capture_output=True)
master, slave = os.openpty()
tty.setraw(slave)
stop = False


def play():
    for f in frames("gs.csv"):
        if stop:
            return
        os.write(master, f)
        time.sleep(0.003)


player = threading.Thread(target=play, daemon=True)
player.start()
r = subprocess.run([exe, "calibrate", "--device", os.ttyname(slave), "--method", "gram-schmidt",
                    "--still-s", "2", "--output", "gs.json", "--json"], stdin=subprocess.DEVNULL,
                   capture_output=True, text=True, timeout=60)
stop = True
open("result.json", "w").write(r.stdout)
try:
    doc = json.loads(r.stdout)
except ValueError:
    doc = None
report(r.returncode == 0 and isinstance(doc, dict), "imucal-ble calibrate --json: one object",
       f"exit {r.returncode}\n{r.stdout}\n{r.stderr[-1500:]}")
if not isinstance(doc, dict):
    sys.exit(1)


def problems(d, name="doc.json"):
    with open(name, "w") as f:
        json.dump(d, f)
    return validate.check_output(schemas, name, "calibrate", None, "ble-calibrate")


report(not problems(doc), "the real result validates against ble-calibrate.schema.json",
       "\n".join(problems(doc)))
# imucal's calibrate schema is another shape: the option --schema is what picks this one
report(bool(validate.check_output(schemas, "result.json", "calibrate")),
       "without --schema ble-calibrate the result is checked against imucal's calibrate "
       "(and fails: the schema must be named)")


def caught(what, change, where):
    d = copy.deepcopy(doc)
    change(d)
    p = problems(d)
    report(any(where in x for x in p), f"planted: {what} is caught ({where})",
           "\n".join(p) or "no problem found")


caught("a 2-row matrix", lambda d: d["matrix"].pop(), "at matrix")
caught("a missing bias_u", lambda d: d.pop("bias_u"), "'bias_u' is a required")
caught("an unknown method", lambda d: d.update(method="ellipsoid"), "at method")
caught("input units in words", lambda d: d.update(input_units="LSB"), "at input_units")
caught("a range for samples (a count)", lambda d: d.update(samples=[0, 10]), "at samples")
caught("a pose without its raw statistics", lambda d: d["poses"][0].pop("raw"),
       "'raw' is a required")
caught("a gyroscope block in a gram-schmidt result",
       lambda d: d.update(gyroscope={"matrix": d["matrix"], "bias": d["bias"]}), "(top level)")
caught("ferraris without its gyroscope", lambda d: d.update(method="ferraris"),
       "'gyroscope' is a required")
caught("six-position with 3 poses", lambda d: d.update(method="six-position"), "at poses")
caught("another command", lambda d: d.update(command="serial"), "at command")
caught("a negative lost_samples", lambda d: d.update(lost_samples=-1), "at lost_samples")
checks.finish()
