#!/usr/bin/env python3
"""imucal-ble --help and usage errors.

Every subcommand's --help: each option that takes a value shows its default
("[default: X]", "[default: none]") unless it is required; each option in UNITS
says its unit in words; every number option is in UNITS or COUNTS (a new option
without its unit fails here); the exit codes close the help. Every usage error
(unknown option, bad number, missing value, missing required option, no
subcommand) exits with 2, like imucal, and with --json prints the error object
{"command", "version", "error": {"code": "usage", "message"}} on stdout.

Usage: help_test.py IMUCAL_BLE WORKDIR"""
import json
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import testlib  # noqa: E402

exe, work = (os.path.abspath(a) for a in sys.argv[1:3])
testlib.fresh_workdir(work)
checks = testlib.Checks(detail_lines=-30)
report = checks.report

# The unit each option with one must name in its description.
UNITS = {
    "--baud": "bits/s",
    "--seconds": "seconds",
    "--scan-seconds": "seconds",
    "--connect-timeout": "seconds",
    "--backoff": "seconds",
    "--backoff-max": "seconds",
    "--max-seconds": "seconds",
    "--status-interval": "seconds",
    "--report-max-s": "seconds",
    "--still-s": "seconds",
    "--tolerance-deg": "degrees",
    "--separation-deg": "degrees",
    "--rotation-angle-deg": "degrees",
}
# Number options that count things (no unit).
COUNTS = {"--max-reconnects", "--max-samples", "--poses"}
OPTION = re.compile(r"^  (-\S.*?)(?:\s{2,}(\S.*))?$")




def options(text):
    """[(names, spec, description)] of the Options: section of a --help."""
    out, in_options = [], False
    for line in text.splitlines():
        if line.startswith("Options:"):
            in_options = True
            continue
        if not in_options:
            continue
        if line and not line.startswith(" "):
            break
        m = OPTION.match(line)
        if m:
            spec = m.group(1)
            names = [n for n in re.split(r"[ ,]", spec.split(" ")[0]) if n.startswith("-")]
            out.append([names, spec, m.group(2) or ""])
        elif line.strip() and out:
            out[-1][2] += (" " if out[-1][2] else "") + line.strip()
    return out


top = subprocess.run([exe, "--help"], capture_output=True, text=True)
subcommands = re.findall(r"^  (serial|scan|stream|calibrate)\s", top.stdout, re.M)
report(top.returncode == 0 and "serial" in subcommands and "calibrate" in subcommands and
       "Exit codes:" in top.stdout, "imucal-ble --help lists the subcommands and the exit codes",
       top.stdout)

for sub in subcommands:
    r = subprocess.run([exe, sub, "--help"], capture_output=True, text=True)
    text = r.stdout
    opts = options(text)
    report(r.returncode == 0 and len(opts) >= 2, f"{sub} --help: exit 0, options listed", text)
    report(re.search(r"Exit codes:\n  0  success\n  1  error.*\n  2  usage.*", text) is not None,
           f"{sub} --help: the exit codes footer", text[-600:])
    for names, spec, desc in opts:
        name = names[-1]
        if name == "--help":
            continue
        takes_value = re.search(r"\b(TEXT|INT|UINT|FLOAT)\b", spec) is not None
        required = "REQUIRED" in spec
        if takes_value and not required:
            report(re.search(r"\[default: [^\]]+\]$", desc) is not None,
                   f"{sub} {name}: the default is shown", f"{spec}  {desc}")
        if re.search(r"\b(INT|UINT|FLOAT)\b", spec):
            report(name in UNITS or name in COUNTS,
                   f"{sub} {name}: a number option with its unit listed in this test",
                   f"{spec}  {desc}: add it to UNITS (with its unit) or COUNTS")
        if name in UNITS:
            report(UNITS[name] in desc, f"{sub} {name}: the unit ({UNITS[name]}) is said",
                   f"{spec}  {desc}")

# Usage errors: exit 2, the message on stderr; with --json the error object on stdout.
CASES = [
    ("no subcommand", []),
    ("an unknown subcommand", ["frobnicate"]),
    ("serial: an unknown option", ["serial", "--device", "x", "--bogus"]),
    ("serial: a bad number", ["serial", "--device", "x", "--baud", "fast"]),
    ("serial: a missing value", ["serial", "--device"]),
    ("serial: the required --device missing", ["serial"]),
    ("serial: a value out of its set", ["serial", "--device", "x", "--calibration-input", "V"]),
    ("calibrate: the required --output missing", ["calibrate", "--device", "x"]),
    ("calibrate: a bad number", ["calibrate", "--device", "x", "-o", "c.json", "--still-s", "5s"]),
    ("calibrate: out of range", ["calibrate", "--device", "x", "-o", "c.json",
                                 "--report-max-s", "0"]),
    ("calibrate: an unknown method", ["calibrate", "--device", "x", "-o", "c.json",
                                      "--method", "magic"]),
    ("calibrate: no sensor given", ["calibrate", "-o", "c.json"]),
]
if "stream" in subcommands:
    CASES.append(("stream: the required --address missing", ["stream"]))
for what, args in CASES:
    r = subprocess.run([exe, *args], capture_output=True, text=True, timeout=20)
    report(r.returncode == 2 and r.stderr.strip() != "" and r.stdout.strip() == "",
           f"usage error ({what}): exit 2, the message on stderr",
           f"exit {r.returncode}\n{r.stdout}\n{r.stderr}")
    if not args:
        continue
    # --json right after the subcommand (at the end it would be --device's value)
    r = subprocess.run([exe, args[0], "--json", *args[1:]], capture_output=True, text=True,
                       timeout=20)
    open("error.json", "w").write(r.stdout)
    valid, why = testlib.validate_output("error.json", "--error")
    try:
        doc = json.loads(r.stdout)
    except ValueError:
        doc = {}
    command = args[0] if args[0] in subcommands else "imucal-ble"
    report(r.returncode == 2 and valid and doc.get("command") == command and
           doc.get("error", {}).get("code") == "usage",
           f"usage error ({what}) --json: exit 2, the usage error object of {command!r}",
           f"exit {r.returncode}\n{r.stdout}\n{r.stderr}\n{why}")

checks.finish()
