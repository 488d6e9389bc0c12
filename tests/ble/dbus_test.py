#!/usr/bin/env python3
"""imucal-ble scan / stream against a fake BlueZ (fake_bluez.py) on a private
dbus-daemon. Usage: dbus_test.py IMUCAL_BLE WORKDIR"""
import os
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import testlib  # noqa: E402
from imucal_packets import ble_script, calibration_json, check_csv  # noqa: E402

exe, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
testlib.fresh_workdir(work)
open("cal.json", "w").write(calibration_json())
checks = testlib.Checks(detail_lines=-25)
report = checks.report
SENSOR = "AA:BB:CC:DD:EE:01"




def python_with_dbus():
    """An interpreter that has dbus-python and GObject (Debian's python3-dbus, python3-gi)."""
    return testlib.python_with("dbus", "gi")


PY = python_with_dbus()
if PY is None:
    print("FAIL no python3 with the dbus and gi modules (install python3-dbus python3-gi)")
    checks.finish(extra_failures=1)

open("bus.conf", "w").write(f"""<!DOCTYPE busconfig PUBLIC "-//freedesktop//DTD D-Bus Bus Configuration 1.0//EN"
 "http://www.freedesktop.org/standards/dbus/1.0/busconfig.dtd">
<busconfig>
  <type>system</type>
  <listen>unix:path={work}/bus</listen>
  <auth>EXTERNAL</auth>
  <policy context="default">
    <allow send_destination="*" eavesdrop="true"/>
    <allow eavesdrop="true"/>
    <allow own="*"/>
    <allow user="*"/>
  </policy>
</busconfig>
""")
if shutil.which("dbus-daemon") is None:
    print("FAIL no dbus-daemon on PATH (install the dbus package: cmake/install-deps.sh)")
    checks.finish(extra_failures=1)
daemon = subprocess.Popen(["dbus-daemon", "--config-file=bus.conf", "--nofork", "--print-address=1"],
                          stdout=subprocess.PIPE, stderr=open("dbus-daemon.log", "w"), text=True)
address = daemon.stdout.readline().strip()
env = dict(os.environ, DBUS_SYSTEM_BUS_ADDRESS=address)
fake = None


def start_fake(mode):
    global fake
    stop_fake()
    fake = subprocess.Popen([PY, os.path.join(HERE, "fake_bluez.py"), mode], env=env,
                            stdout=subprocess.PIPE, text=True)
    line = fake.stdout.readline().strip()
    if line != "ready":
        raise SystemExit(f"fake BlueZ ({mode}) did not start: {line!r}")


def stop_fake():
    global fake
    if fake is not None:
        fake.terminate()
        fake.wait(5)
        fake = None


def run(*args, timeout=20):
    try:
        r = subprocess.run([exe, *args], env=env, capture_output=True, text=True, timeout=timeout)
        return r.returncode, r.stdout, r.stderr
    except subprocess.TimeoutExpired as e:
        return -999, e.stdout or "", (e.stderr or "") + "\n(timed out)"


def expect(name, code, text, *args):
    rc, out, err = run(*args)
    ok = rc == code and text in out + err
    report(ok, name, f"exit {rc} (expected {code}); expected text: {text}\n{out}{err}")
    return rc, out, err


try:
    expect("without BlueZ on the bus: says BlueZ is not running", 1,
           "BlueZ is not running: org.bluez is not on the system bus", "scan", "--seconds", "0.2")
    expect("invalid address is refused", 1,
           "--address: '12:34:56' is not a Bluetooth address", "stream", "--address", "12:34:56")
    expect("invalid address with bad hex is refused", 1, "is not a Bluetooth address",
           "stream", "--address", "AA:BB:CC:DD:EE:GG")

    start_fake("no-adapter")
    expect("no adapter", 1, "no Bluetooth adapter: BlueZ reports no org.bluez.Adapter1",
           "scan", "--seconds", "0.2")
    start_fake("adapter-off")
    expect("adapter off", 1, "Bluetooth adapter /org/bluez/hci0 is powered off",
           "stream", "--address", SENSOR)

    start_fake("normal")
    rc, out, err = expect("scan lists the devices", 0, "2 devices, 1 with the imucal sensor service",
                          "scan", "--seconds", "1")
    lines = out.splitlines()
    sensor = [l for l in lines if l.startswith(SENSOR)]
    other = [l for l in lines if l.startswith("AA:BB:CC:DD:EE:02")]
    report(len(sensor) == 1 and "-52" in sensor[0] and "imucal-sensor" in sensor[0]
           and "[imucal sensor]" in sensor[0], "scan: sensor with name, RSSI and the mark", out)
    report(len(other) == 1 and "-71" in other[0] and "Other Watch" in other[0]
           and "[imucal sensor]" not in other[0], "scan: other device listed, not marked", out)
    report(lines.index(sensor[0]) < lines.index(other[0]) if sensor and other else False,
           "scan: sensors listed first", out)

    start_fake("normal")
    expect("unknown device is not found", 1,
           "device AA:BB:CC:DD:EE:99 not found: not seen in a 1.0 s scan",
           "stream", "--address", "aa:bb:cc:dd:ee:99", "--scan-seconds", "1")
    start_fake("refuse")
    expect("connection refused", 1,
           "connection refused by AA:BB:CC:DD:EE:01: org.bluez.Error.Failed: Connection refused",
           "stream", "--address", SENSOR, "--scan-seconds", "1")
    start_fake("no-service")
    expect("service missing", 1, "AA:BB:CC:DD:EE:01 does not offer the imucal sensor service "
           "8e65ca46-d625-4273-9273-8767bf7d0001 (its services: 0000180f",
           "stream", "--address", SENSOR, "--scan-seconds", "1")
    start_fake("no-char")
    expect("characteristic missing", 1, "has no sample characteristic "
           "8e65ca46-d625-4273-9273-8767bf7d0002", "stream", "--address", SENSOR,
           "--scan-seconds", "1")

    # The scripted stream: gap, truncated, oversized, wrong version, dropped link.
    _, good, want = ble_script()
    start_fake("normal")
    t0 = time.time()
    rc, out, err = run("stream", "--address", SENSOR.lower(), "--scan-seconds", "2",
                       "--record", "ble.csv", "--calibration", "cal.json",
                       "--max-samples", str(len(good)), "--backoff", "0.3",
                       "--status-interval", "0.1")
    both = out + err
    report(rc == 0 and "summary (limit reached)" in out,
           f"stream ends after the {len(good)} good samples with status 0", f"exit {rc}\n{both}")
    report("not known to BlueZ yet; scanning" in err and "streaming from AA:BB:CC:DD:EE:01" in err,
           "stream discovers the device and subscribes", err)
    for text in ("truncated: the header announces 3 samples (62 bytes)",
                 "oversized: 4 bytes after the 3 announced samples",
                 "wrong version: format version 2, this decoder reads version 1"):
        report(text in err, "error message: " + text.split(":")[0], err)
    for text in ("6 samples lost before packet 7 (sequence 24, expected 18)",
                 "3 samples lost before packet 9 (sequence 30, expected 27)",
                 "6 samples lost before packet 12 (sequence 39, expected 33)",
                 "6 samples lost before packet 14 (sequence 51, expected 45)"):
        report(text in err, "lost samples reported: " + text.split(" (")[0], err)
    report(f"lost samples: {want['lost']} in {want['gaps']} gaps" in out and
           f"rejected packets: {want['rejected']} (truncated 1, oversized 1, wrong version 1)" in out,
           "summary: lost-sample count and rejections", out)
    report("link to AA:BB:CC:DD:EE:01 lost; reconnecting in 0.3 s" in err and
           "reconnected to AA:BB:CC:DD:EE:01 after 1 attempt" in err and "reconnects: 1" in out,
           "dropped link: reconnects by itself and says so", err + out)
    report("tilt [" in out and "nearest +Z up" in out and "correction: " in out,
           "live status block printed", out)
    check_csv("ble.csv", good, report, "BLE CSV")

    # Ctrl-C: clean stop with a summary and a complete CSV.
    start_fake("endless")
    proc = subprocess.Popen([exe, "stream", "--address", SENSOR, "--scan-seconds", "2",
                             "--record", "sigint.csv", "--status-interval", "0"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    end = time.time() + 10
    while time.time() < end and not (os.path.exists("sigint.csv") and
                                     sum(1 for _ in open("sigint.csv")) - 1 >= 30):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    rows = sum(1 for _ in open("sigint.csv")) - 1 if os.path.exists("sigint.csv") else 0
    report(proc.returncode == 0 and "summary (interrupted)" in out and
           f"recorded: sigint.csv ({rows} samples)" in out and rows >= 30,
           "Ctrl-C stops cleanly with a summary; the CSV holds every sample counted",
           f"exit {proc.returncode}, {rows} rows\n{out}{err}")
    import csv as _csv
    seqs = [int(r["seq"]) for r in _csv.DictReader(open("sigint.csv"))]
    report(seqs == list(range(len(seqs))), "Ctrl-C CSV: samples 0.. in order, none missing",
           str(seqs[:20]))
finally:
    stop_fake()
    daemon.terminate()
    daemon.wait(5)

checks.finish()
