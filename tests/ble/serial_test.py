#!/usr/bin/env python3
"""imucal-ble serial against a pseudo-terminal pair: COBS frames written to the
master side, the reader on the slave side. Usage: serial_test.py IMUCAL_BLE WORKDIR"""
import os
import shutil
import subprocess
import sys
import time
import tty

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from imucal_packets import FLAG_START, calibration_json, check_csv, packet, serial_frame  # noqa

exe, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
os.chdir(work)
open("cal.json", "w").write(calibration_json())
passed = failed = 0


def report(ok, name, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print("ok   " + name)
    else:
        failed += 1
        print("FAIL " + name)
        for line in detail.splitlines()[-20:]:
            print("     | " + line)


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
report("tilt [" in out and "nearest +z up" in out and "correction: " in out,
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

print(f"{passed} passed, {failed} failed")
sys.exit(1 if failed else 0)
