#!/usr/bin/env python3
"""imucal-ble serial against a pseudo-terminal pair: COBS frames written to the
master side, the reader on the slave side. Usage: serial_test.py IMUCAL_BLE WORKDIR"""
import os
import subprocess
import sys
import time
import tty

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import testlib  # noqa: E402
from imucal_packets import FLAG_START, calibration_json, check_csv, packet, serial_frame  # noqa

exe, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
testlib.fresh_workdir(work)
open("cal.json", "w").write(calibration_json())
checks = testlib.Checks(detail_lines=-20)
report = checks.report




def pty_pair():
    master, slave = os.openpty()
    tty.setraw(slave)
    return master, slave, os.ttyname(slave)


def wait_rows(path, n, timeout=10.0):
    end = time.time() + timeout
    while time.time() < end:
        if os.path.exists(path) and sum(1 for _ in open(path)) - 1 >= n:
            return True
        time.sleep(0.02)
    return False


# --- 1: a stream with line noise, a CRC error, gaps, frames split across writes
master, slave, dev = pty_pair()
proc = subprocess.Popen([exe, "serial", "--device", dev, "--record", "serial.csv",
                         "--calibration", "cal.json", "--max-samples", "24",
                         "--status-interval", "0.2"],
                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
good = []
chunks = [b"\x13\x37\xff\x01\x00"]  # line noise, then a delimiter: one bad frame
for first in (0, 3, 6):
    chunks.append(serial_frame(packet(first, 3, FLAG_START if first == 0 else 0)))
    good += range(first, first + 3)
chunks.append(serial_frame(packet(9, 3), corrupt=True))  # CRC mismatch: 9..11 lost
for first in (12, 15, 21):                                 # 18..20 never sent
    chunks.append(serial_frame(packet(first, 3)))
    good += range(first, first + 3)
chunks.append(b"\x00\x00")                                 # empty frames are skipped
tail = serial_frame(packet(24, 3)) + serial_frame(packet(27, 3))
good += list(range(24, 30))
for c in chunks:
    os.write(master, c)
    time.sleep(0.01)
for i in range(0, len(tail), 7):                           # frames split at odd places
    os.write(master, tail[i:i + 7])
    time.sleep(0.005)
try:
    out, err = proc.communicate(timeout=20)
except subprocess.TimeoutExpired:
    proc.kill()
    out, err = proc.communicate()
both = out + err
report(proc.returncode == 0, "serial stream ends at --max-samples with status 0",
       f"exit {proc.returncode}\n{both}")
report("reading " + dev in err, "reader says what it reads", err)
report("bad COBS frame" in err and "CRC mismatch" in err and "computed 0x" in err,
       "line noise and the CRC error are reported", err)
report("3 samples lost before packet 6 (sequence 12, expected 9)" in err and
       "3 samples lost before packet 8 (sequence 21, expected 18)" in err,
       "each gap is reported with its sample count", err)
report("lost samples: 6 in 2 gaps" in out and
       "rejected packets: 2 (bad COBS frame 1, CRC mismatch 1)" in out and
       "summary (limit reached)" in out, "summary counts lost samples and rejections", out)
report("tilt [" in out and "nearest +Z up" in out and "correction: " in out,
       "live status block printed", out)
check_csv("serial.csv", good, report, "serial CSV")
os.close(master)
os.close(slave)

# --- 2: the other end hangs up
master, slave, dev = pty_pair()
proc = subprocess.Popen([exe, "serial", "--device", dev, "--record", "hup.csv",
                         "--calibration", "cal.json"],
                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
os.write(master, serial_frame(packet(0, 3, FLAG_START)) + serial_frame(packet(3, 3)))
arrived = wait_rows("hup.csv", 6)
os.close(slave)
os.close(master)
try:
    out, err = proc.communicate(timeout=10)
except subprocess.TimeoutExpired:
    proc.kill()
    out, err = proc.communicate()
report(arrived and proc.returncode == 0 and "closed (hang-up)" in err and
       "summary (device closed)" in out, "hang-up ends the reader cleanly with a summary",
       f"exit {proc.returncode}\n{out}{err}")
check_csv("hup.csv", list(range(6)), report, "CSV before the hang-up")

# --- 3: errors named
r = subprocess.run([exe, "serial", "--device", os.path.join(work, "no-such-tty")],
                   capture_output=True, text=True)
report(r.returncode == 1 and "cannot open" in r.stderr and "no-such-tty" in r.stderr,
       "missing device is named", r.stderr)
r = subprocess.run([exe, "serial", "--device", "cal.json"], capture_output=True, text=True)
report(r.returncode == 1 and "is not a serial device" in r.stderr, "a regular file is refused",
       r.stderr)
master, slave, dev = pty_pair()
r = subprocess.run([exe, "serial", "--device", dev, "--baud", "12345"], capture_output=True,
                   text=True)
report(r.returncode == 1 and "--baud 12345 is not supported" in r.stderr, "bad baud rate named",
       r.stderr)
r = subprocess.run([exe, "serial", "--device", dev, "--target", "up"], capture_output=True,
                   text=True)
report(r.returncode == 1 and "--target: 'up' is not an axis" in r.stderr, "bad target named",
       r.stderr)
os.close(master)
os.close(slave)

# --- 4: a board that skips its counter (issue 14 item 16): the device clock runs on, so the
# jumps are counter faults, not lost samples; the --json summary says so too.
import json  # noqa: E402
master, slave, dev = pty_pair()
proc = subprocess.Popen([exe, "serial", "--device", dev, "--record", "skip.csv", "--json",
                         "--calibration", "cal.json",
                         "--max-samples", "15"],
                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
frames = serial_frame(packet(0, 3, FLAG_START)) + serial_frame(packet(3, 3))
frames += serial_frame(packet(6, 3, seq=20006))           # the counter jumps by 20000
frames += serial_frame(packet(9, 3, seq=20009))
frames += serial_frame(packet(12, 3, seq=20011))          # and steps back by one
os.write(master, frames)
try:
    out, err = proc.communicate(timeout=20)
except subprocess.TimeoutExpired:
    proc.kill()
    out, err = proc.communicate()
try:
    summary = json.loads(out)
except ValueError:
    summary = {}
report(proc.returncode == 0 and summary.get("samples") == 15 and
       summary.get("lost_samples") == 0 and summary.get("gaps") == 0 and
       summary.get("counter_faults") == 2 and
       summary.get("counter_claimed_lost_samples") == 20000 + 65535,
       "counter jumps the clock contradicts are counter faults, not lost samples (--json)",
       f"exit {proc.returncode}\n{out}{err}")
report("sequence counter fault at packet 3: sequence 20006, expected 6 (the counter claims 20000 "
       "lost samples), but the device clock shows no gap: counted as 0 lost" in err and
       "expected 20012 (the counter claims 65535 lost samples)" in err and
       "lost before packet" not in err,
       "the counter fault is reported, no lost samples", err)
report("tilt [" not in out and "stream " not in out, "--json prints no status blocks", out)
open("summary.json", "w").write(out)
valid, why = testlib.validate_output("summary.json", "--command", "serial", "--no-error")
report(valid and summary.get("command") == "serial" and "version" in summary,
       "the --json summary names its command and validates (cmake/schema)", why + out)
# --json errors: a JSON object {"command", "version", "error": {"code", "message"}} on
# stdout, the message on stderr, the exit status unchanged.
for args, code, rc_want in ((["--device", dev, "--target", "up"], "invalid_argument", 1),
                            (["--device", os.path.join(work, "no-such-tty")], "io", 1),
                            ([], "usage", 2)):  # 2: a usage error, like imucal
    r = subprocess.run([exe, "serial", "--json"] + args, capture_output=True, text=True)
    open("error.json", "w").write(r.stdout)
    valid, why = testlib.validate_output("error.json", "--command", "serial", "--error")
    try:
        e = json.loads(r.stdout)["error"]
    except (ValueError, KeyError, TypeError):
        e = {}
    report(valid and e.get("code") == code and
           r.returncode == rc_want and
           e.get("message", "?") in r.stderr,
           f"--json error ({code}): an error object on stdout, the exit status unchanged",
           f"exit {r.returncode}\n{r.stdout}{r.stderr}{why}")
check_csv("skip.csv", list(range(15)), report, "CSV of the skipping board")
os.close(master)
os.close(slave)

# --- 5: --max-seconds and --status-interval out of range are refused, in words
for opt, val in (("--max-seconds", "-1"), ("--max-seconds", "nan"), ("--max-seconds", "inf"),
                 ("--status-interval", "-0.5")):
    r = subprocess.run([exe, "serial", "--device", "cal.json", opt, val], capture_output=True,
                       text=True, timeout=20)
    report(r.returncode == 1 and (opt + ": ") in r.stderr and "is not a duration" in r.stderr and
           "positive, finite number of seconds" in r.stderr and "cannot open" not in r.stderr and
           "serial device" not in r.stderr,
           f"{opt} {val} is refused with the range in words", f"exit {r.returncode}\n{r.stderr}")

checks.finish()
