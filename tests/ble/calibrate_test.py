#!/usr/bin/env python3
"""imucal-ble calibrate end to end: whole simulated sessions (the project's
simulator, `imucal simulate --procedure sequence --truth`, turned into packets
here) played by the fake BlueZ on a private dbus-daemon (BLE) or written to a
pseudo-terminal pair (serial), with imucal-ble inside a pseudo-terminal so that
the keys are real keystrokes. Each session has a wrong (tilted) pose, a jolt, a
sequence gap and a dropped link in the middle of captures, and the keys space,
r, c and q; the saved calibration is checked against the simulated truth.

The bound: every element of the saved S and b lies within 3 of the method's
reported 1-sigma (u(S), u(b), printed by imucal-ble) of the value the method
gives for the noise-free readings of the truth: the truth itself for
six-position (its closed form is exact for exact poses), and for gram-schmidt
the 3-pose rule and Gram-Schmidt factorisation of the noise-free pose means
(the rule's bias carries g sin(e)/2 of each axis's skew e, a systematic error
the noise sigma does not cover; see include/imucal/bias.hpp).

Usage: calibrate_test.py IMUCAL_BLE IMUCAL WORKDIR [ble|serial|all]"""
import csv
import json
import math
import os
import re
import select
import shutil
import signal
import subprocess
import sys
import termios
import threading
import time
import tty

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import testlib  # noqa: E402
from imucal_packets import FLAG_START, HEADER, SAMPLE, serial_frame  # noqa: E402

exe, imucal, work = (os.path.abspath(a) for a in sys.argv[1:4])
which = sys.argv[4] if len(sys.argv) > 4 else "all"
testlib.fresh_workdir(work)
checks = testlib.Checks(detail_lines=-40)
report = checks.report
SENSOR = "AA:BB:CC:DD:EE:01"
RATE = 100.0
ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")




# ------------------------------------------------------------------ the session script

def simulate(name, poses, seed, procedure="sequence"):
    """Runs the simulator; returns the rows (t, (ax, ay, az), (gx, gy, gz)) in counts and the truth."""
    args = [imucal, "simulate", "--procedure", procedure, "--seed", str(seed), "--rate", str(RATE),
            "--output", name + ".csv", "--truth", name + "-truth.json"]
    for p in poses:
        args += ["--pose", p]
    subprocess.run(args, check=True, capture_output=True)
    rows = []
    for r in csv.DictReader(open(name + ".csv")):
        rows.append((float(r["t"]), tuple(int(round(float(r[k]))) for k in ("ax", "ay", "az")),
                     tuple(int(round(float(r[k]))) for k in ("gx", "gy", "gz"))))
    return rows, json.load(open(name + "-truth.json"))


def still_start(poses, k):
    """Index of the first sample of pose k's still part (poses UP:STILL[:MOVE], from t = 0)."""
    t = 0.0
    for p in poses[:k]:
        f = p.split(":")
        t += float(f[1]) + (float(f[2]) if len(f) > 2 else 2.0)
    return int(round(t * RATE))


def clip16(v):
    return max(-32768, min(32767, v))


def build_events(rows, marks, per_packet=10):
    """Packets of `per_packet` samples; `marks` maps a sample index to what happens
    before it: ("pause", name), ("disconnect", skipped), ("gap", skipped), ("jolt", n)."""
    events, pending, first = [], [], True
    skip = 0
    jolt = 0

    def flush():
        nonlocal pending, first
        if not pending:
            return
        seq = pending[0][0]
        out = HEADER.pack(1, FLAG_START if first else 0, seq & 0xFFFF, 0, 0, len(pending), 0)
        for i, t, a, g in pending:
            out += SAMPLE.pack((1_000_000 + int(round(t * 1e6))) & 0xFFFFFFFF, *a, *g, -1200)
        events.append(["packet", out.hex()])
        pending, first = [], False

    for i, (t, a, g) in enumerate(rows):
        if i in marks:
            flush()
            kind, arg = marks[i]
            if kind == "pause":
                events.append(["pause", arg])
            elif kind == "disconnect":
                events.append(["disconnect"])
                skip = arg
            elif kind == "gap":
                skip = arg
            elif kind == "jolt":
                jolt = arg
        if skip > 0:
            skip -= 1
            continue
        if jolt > 0:
            jolt -= 1
            a = tuple(clip16(v + 8192) for v in a)  # a knock of 0.5 g on every axis
            g = tuple(clip16(v + 3000) for v in g)
        pending.append((i, t, a, g))
        if len(pending) == per_packet:
            flush()
    flush()
    return events


# ------------------------------------------------------------------ imucal-ble in a pty

class Terminal:
    """imucal-ble with stdin, stdout and stderr on a pseudo-terminal; collects its output."""

    def __init__(self, args, env=None):
        self.master, self.slave = os.openpty()
        self.proc = subprocess.Popen([exe, *args], stdin=self.slave, stdout=self.slave,
                                     stderr=self.slave, env=env, start_new_session=True)
        self.raw = b""
        self.pos = 0  # where the next wait starts looking

    def pump(self, timeout=0.05):
        r, _, _ = select.select([self.master], [], [], timeout)
        if r:
            try:
                self.raw += os.read(self.master, 65536)
            except OSError:
                pass

    def text(self):
        return ANSI.sub("", self.raw.decode("utf-8", "replace")).replace("\r", "")

    def wait_for(self, pattern, timeout=30.0):
        end = time.time() + timeout
        rx = re.compile(pattern)
        while time.time() < end:
            m = rx.search(self.text(), self.pos)
            if m:
                self.pos = m.end()
                return True
            if self.proc.poll() is not None:
                self.pump(0.2)
                m = rx.search(self.text(), self.pos)
                if m:
                    self.pos = m.end()
                return bool(m)
            self.pump()
        return False

    def key(self, k):
        os.write(self.master, k.encode())

    def finish(self, timeout=60.0):
        end = time.time() + timeout
        while self.proc.poll() is None and time.time() < end:
            self.pump()
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        for _ in range(20):
            self.pump(0.02)
        return self.proc.returncode

    def restored(self):
        """Whether the terminal is back in canonical mode with echo."""
        lflag = termios.tcgetattr(self.slave)[3]
        return bool(lflag & termios.ICANON) and bool(lflag & termios.ECHO)

    def close(self):
        os.close(self.master)
        os.close(self.slave)


def drive(term, handshakes, name):
    """For each pause: wait for its cue, press its key, wait for the reaction, release the pause."""
    for pause, cue, key, reaction in handshakes:
        ok = term.wait_for(cue)
        report(ok, f"{name}: {pause}: cue /{cue}/ shown", term.text()[-3000:])
        if not ok:
            return False
        if key is not None:
            term.key(key)
            ok = term.wait_for(reaction, 15)
            report(ok, f"{name}: {pause}: key {key!r} -> /{reaction}/", term.text()[-3000:])
        open(pause, "w").close()
        if not ok:
            return False
    return True


# ------------------------------------------------------------------ checks against the truth

def matmul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def inv3(M):
    a, b, c = M[0]
    d, e, f = M[1]
    g, h, i = M[2]
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return [[(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det],
            [(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det],
            [(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det]]


def truth_in(truth, units):
    """The truth's accelerometer (S, b) for input in `units` (the simulator's are counts)."""
    S, b = truth["accelerometer"]["matrix"], truth["accelerometer"]["bias"]
    if units == "counts":
        return S, b
    return [[v * 16384.0 for v in r] for r in S], [v / 16384.0 for v in b]


def gram_schmidt_expected(S, b):
    """What gram-schmidt gives for the noise-free readings of +X, +Y, +Z up: the 3-pose
    bias rule, then M = L Q (Gram-Schmidt of M's rows), S = L^-1 (gravity 1)."""
    F = inv3(S)  # raw = F a + b
    m = [[F[r][j] + b[r] for r in range(3)] for j in range(3)]  # m[j]: pose j's mean
    bb = [(m[1][0] + m[2][0]) / 2, (m[0][1] + m[2][1]) / 2, (m[0][2] + m[1][2]) / 2]
    M = [[m[j][i] - bb[i] for j in range(3)] for i in range(3)]  # column j = pose j
    q, L = [], [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        r = list(M[i])
        for j in range(i):
            L[i][j] = sum(M[i][k] * q[j][k] for k in range(3))
            r = [r[k] - L[i][j] * q[j][k] for k in range(3)]
        L[i][i] = math.sqrt(sum(v * v for v in r))
        q.append([v / L[i][i] for v in r])
    return inv3(L), bb


def parse_result(text):
    """The saved S, b and their 1-sigma as imucal-ble prints them."""
    S, uS, b, ub = [], [], None, None
    num = r"[-+0-9.eE]+"
    for line in text.splitlines():
        m = re.match(rf"\s+S\s+\[\s*({num})\s+({num})\s+({num})\]\s+u\(S\) 1-sigma \[({num}) ({num}) "
                     rf"({num})\]", line)
        if m and len(S) < 3:
            S.append([float(m.group(k)) for k in (1, 2, 3)])
            uS.append([float(m.group(k)) for k in (4, 5, 6)])
        m = re.match(rf"\s+b\s+\[\s*({num})\s+({num})\s+({num})\]\s+u\(b\) 1-sigma \[({num}) ({num}) "
                     rf"({num})\]", line)
        if m and b is None:
            b = [float(m.group(k)) for k in (1, 2, 3)]
            ub = [float(m.group(k)) for k in (4, 5, 6)]
    return S, uS, b, ub


def check_truth(name, text, path, want_S, want_b, block="accelerometer"):
    if block == "gyroscope":
        text = text[text.index("gyroscope (rad/s)"):] if "gyroscope (rad/s)" in text else ""
        text = re.sub(r"b  \(([^,]+), ([^,]+), ([^)]+)\)   u\(b\) 1-sigma \(([^,]+), ([^,]+), ([^)]+)\)",
                      r"b  [\1 \2 \3]   u(b) 1-sigma [\4 \5 \6]", text).replace("[ ", "[")
    S, uS, b, ub = parse_result(text)
    if len(S) != 3 or b is None:
        report(False, f"{name}: the result block with u(S) and u(b) is printed", text[-3000:])
        return
    cal = json.load(open(path))[block]
    saved_ok = all(abs(cal["matrix"][i][j] - S[i][j]) <= 1e-8 * max(1.0, abs(S[i][j])) * 10
                   for i in range(3) for j in range(3)) and \
        all(abs(cal["bias"][i] - b[i]) <= 1e-6 * max(1.0, abs(b[i])) for i in range(3))
    report(saved_ok, f"{name}: the file holds the printed {block} calibration", json.dumps(cal))
    worst, where = 0.0, ""
    for i in range(3):
        for j in range(3):
            sig = max(uS[i][j], 1e-15)
            z = abs(cal["matrix"][i][j] - want_S[i][j]) / sig
            if want_S[i][j] == 0.0 and cal["matrix"][i][j] == 0.0:
                z = 0.0
            if z > worst:
                worst, where = z, f"S[{i}][{j}] {cal['matrix'][i][j]:.9g} vs {want_S[i][j]:.9g} (u {sig:.3g})"
        z = abs(cal["bias"][i] - want_b[i]) / max(ub[i], 1e-15)
        if z > worst:
            worst, where = z, f"b[{i}] {cal['bias'][i]:.9g} vs {want_b[i]:.9g} (u {ub[i]:.3g})"
    report(worst <= 3.0, f"{name}: saved {block} calibration within 3 sigma of the truth "
                         f"(worst {worst:.2f} sigma: {where})", json.dumps(cal))


# ------------------------------------------------------------------ transports

def python_with_dbus():
    return testlib.python_with("dbus", "gi")


class Bus:
    """A private dbus-daemon with the fake BlueZ playing a script."""

    def __init__(self):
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
        self.daemon = subprocess.Popen(["dbus-daemon", "--config-file=bus.conf", "--nofork",
                                        "--print-address=1"], stdout=subprocess.PIPE,
                                       stderr=open("dbus-daemon.log", "w"), text=True)
        self.env = dict(os.environ, DBUS_SYSTEM_BUS_ADDRESS=self.daemon.stdout.readline().strip())
        self.fake = None

    def play(self, events, py):
        self.stop_fake()
        json.dump(events, open("script.json", "w"))
        env = dict(self.env, IMUCAL_FAKE_SCRIPT=os.path.abspath("script.json"),
                   IMUCAL_FAKE_PERIOD_MS="4")
        self.fake = subprocess.Popen([py, os.path.join(HERE, "fake_bluez.py"), "script"], env=env,
                                     stdout=subprocess.PIPE, text=True, cwd=work)
        line = self.fake.stdout.readline().strip()
        if line != "ready":
            raise SystemExit(f"fake BlueZ did not start: {line!r}")

    def stop_fake(self):
        if self.fake is not None:
            self.fake.terminate()
            self.fake.wait(5)
            self.fake = None

    def close(self):
        self.stop_fake()
        self.daemon.terminate()
        self.daemon.wait(5)


class SerialPlayer(threading.Thread):
    """Writes the script's packets as COBS frames to a pty pair's master; a pause waits
    for its file; a disconnect is a gap (a serial line has no link to drop)."""

    def __init__(self, events):
        super().__init__(daemon=True)
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.device = os.ttyname(self.slave)
        self.events = events
        self.stop = False

    def run(self):
        for ev in self.events:
            if self.stop:
                return
            if ev[0] == "pause":
                while not os.path.exists(ev[1]) and not self.stop:
                    time.sleep(0.01)
            elif ev[0] == "packet":
                try:
                    os.write(self.master, serial_frame(bytes.fromhex(ev[1])))
                except OSError:
                    return
                time.sleep(0.004)
        while not self.stop:
            time.sleep(0.05)  # stay open: the reader ends when it is done


# ------------------------------------------------------------------ the sessions

# +Z (captured, then r redoes it), a pose 20 deg off +X (rejected: too far), +X (jolted
# mid-capture), +Z again (8 samples lost mid-capture), -X (the link drops mid-capture),
# +Y (space captures it early), -Y (c cancels its capture), -Z.
SIX_POSES = ["+z:4:2", "0.94,0.342,0:4:2", "+x:6:2", "+z:6:2", "-x:6:2", "+y:5:2", "-y:6:2",
             "-z:4:2"]


def six_position_marks(poses, link_drop):
    s = lambda k, sec: still_start(poses, k) + int(round(sec * RATE))  # noqa: E731
    marks = {
        s(0, 3.1): ("pause", "go-r"),            # +Z captured: r redoes it
        s(3, 2.0): ("gap", 8),                   # 8 samples lost mid-capture
        s(2, 1.8): ("jolt", 3),                  # a knock mid-capture of +X
        s(5, 1.6): ("pause", "go-space"),        # capturing +Y: space captures now
        s(6, 1.6): ("pause", "go-c"),            # capturing -Y: c cancels the capture
    }
    marks[s(4, 2.0)] = ("disconnect", 40) if link_drop else ("gap", 40)
    return marks


SIX_HANDSHAKES = [
    ("go-r", r"captured \+Z up \(pose 5 of 6\)", "r", r"key r: redo \+Z up"),
    # (the progress cue: the capture holds samples, at least 0.2 s of them)
    ("go-space", r"capturing \+Y up: [1-9]0 %", " ", r"captured \+Y up \(pose 3 of 6\) \(manual\)"),
    ("go-c", r"capturing -Y up: [1-9]0 %", "c",
     r"capture interrupted: -Y up after [0-9.]+ of 2\.00 s \(cancelled with the c key\)"),
]


def common_checks(name, text, link_drop):
    report(re.search(r"REJECTED \(capture interrupted\): capture interrupted: \+Z up after "
                     r"[0-9.]+ of 2\.00 s \(8 samples lost\)", text) is not None,
           f"{name}: samples lost mid-capture restart the capture, and it says so", text[-4000:])
    report(re.search(r"REJECTED \(too far from the required direction\): too far from the required "
                     r"direction \((1[5-9]|2[0-5])\.[0-9] deg\): \+X up must be within 10\.0 deg", text) is not None,
           f"{name}: the tilted (wrong) pose is rejected with its reason", text[-4000:])
    report(re.search(r"REJECTED \(moved during capture\): moved during capture of \+X up .*\(jolt\)",
                     text) is not None, f"{name}: the jolt restarts the +X capture", text[-4000:])
    if link_drop:
        report(re.search(r"capture interrupted: -X up after [0-9.]+ of 2\.00 s \(link lost\)", text)
               is not None and "PAUSED: link lost" in text and "resumed: link restored" in text and
               "reconnected to AA:BB:CC:DD:EE:01" in text,
               f"{name}: the dropped link pauses the session, interrupts the capture, resumes",
               text[-4000:])
    else:
        report(re.search(r"capture interrupted: -X up after [0-9.]+ of 2\.00 s \(40 samples lost\)",
                         text) is not None, f"{name}: a gap of 40 samples interrupts -X", text[-4000:])
    for pose in ("+Z up", "+X up", "-X up", "+Y up", "-Y up", "-Z up"):
        report(re.search(r"captured " + re.escape(pose) + r" \(pose \d of 6\)", text) is not None,
               f"{name}: {pose} captured", text[-3000:])
    report("tilt [" in text and "correction: " in text and "wanted: " in text and
           "keys: space capture now  r redo the last pose  c cancel the capture  q quit" in text and
           "capture: [" in text and "last rejection" in text,
           f"{name}: the status block shows gauge, correction, wanted pose, progress, keys",
           text[-3000:])
    for pose in ("+X up", "-X up", "+Y up", "-Y up", "+Z up", "-Z up"):
        ok = re.search(r"pose " + re.escape(pose) + r"  n = \d+", text) is not None
        if not ok:
            break
    report("BEFORE calibration (raw" in text and "AFTER calibration (g, six-position)" in text and
           ok and text.count("3 u_A") == 12 and "angle between axes (deg)" in text and
           "angles between sensor axes (deg)" in text,
           f"{name}: the before/after table per pose (mean, min, max, u_A, 2u_A, 3u_A, angles)",
           text[-6000:])


def run_six_position_ble(bus, py):
    name = "BLE six-position"
    rows, truth = simulate("six", SIX_POSES, 11)
    events = build_events(rows, six_position_marks(SIX_POSES, True))
    for f in ("go-r", "go-space", "go-c"):
        if os.path.exists(f):
            os.remove(f)
    # An existing calibration file: its gyroscope block is kept.
    json.dump({"format": "imucal-calibration", "version": 1,
               "gyroscope": {"matrix": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0.5, 0.25, 0.125],
                             "gravity": 1.0, "method": "kept"}}, open("six.json", "w"))
    bus.play(events, py)
    term = Terminal(["calibrate", "--address", SENSOR, "--method", "six-position", "--still-s", "2",
                     "--output", "six.json", "--record", "six-raw.csv", "--scan-seconds", "2",
                     "--backoff", "0.3"], env=bus.env)
    drive(term, SIX_HANDSHAKES, name)
    rc = term.finish(90)
    text = term.text()
    open("six-output.txt", "w").write(text)
    report(rc == 0 and "updated accelerometer block of six.json; kept gyroscope" in text,
           f"{name}: done, saved, exit 0; the file's gyroscope block is kept", f"exit {rc}\n" + text[-3000:])
    common_checks(name, text, True)
    if os.path.exists("six.json"):
        kept = json.load(open("six.json")).get("gyroscope", {})
        report(kept.get("bias") == [0.5, 0.25, 0.125] and kept.get("method") == "kept",
               f"{name}: the gyroscope block is unchanged", json.dumps(kept))
        want_S, want_b = truth_in(truth, "g")
        check_truth(name, text, "six.json", want_S, want_b)
    report(term.restored(), f"{name}: the terminal is back in canonical mode with echo")
    term.close()


def run_gram_schmidt_ble(bus, py):
    """Without a terminal (pipes): plain lines, no cursor movement, no keys read."""
    name = "BLE gram-schmidt (counts, no terminal)"
    poses = ["+x:4:2", "+y:4:2", "+z:4:2"]
    rows, truth = simulate("gs", poses, 5)
    bus.play(build_events(rows, {}), py)
    r = subprocess.run([exe, "calibrate", "--address", SENSOR, "--method", "gram-schmidt",
                        "--still-s", "2", "--input-units", "counts", "--output", "gs.json",
                        "--report", "gs-report.html",
                        "--scan-seconds", "2", "--status-interval", "0.2"], env=bus.env,
                       stdin=subprocess.DEVNULL, capture_output=True, text=True, timeout=60)
    text = r.stdout + r.stderr
    open("gs-output.txt", "w").write(text)
    report(r.returncode == 0 and "saved accelerometer calibration to gs.json" in text and
           "BEFORE calibration (raw, counts)" in text and "AFTER calibration (g, gram-schmidt)" in text,
           f"{name}: done, table printed, saved", f"exit {r.returncode}\n" + text[-3000:])
    report("\x1b[" not in text and text.count("keys: none (standard input is not a terminal)") >= 2 and
           "captured +Y up (pose 2 of 3)" in text,
           f"{name}: plain status blocks and event lines, no escape sequences", text[-3000:])
    if os.path.exists("gs.json"):
        cal = json.load(open("gs.json"))["accelerometer"]
        report(cal.get("units") == {"input": "counts", "output": "g"},
               f"{name}: the block says counts in, g out", json.dumps(cal))
        S, b = truth_in(truth, "counts")
        want_S, want_b = gram_schmidt_expected(S, b)
        check_truth(name, text, "gs.json", want_S, want_b)
    check_report_page(name, text, "gs-report.html", ["+X up", "+Y up", "+Z up"], "gs.json")


def check_report_page(name, text, path, labels, output):
    """The --report page: written after the calibration, one self-contained HTML file with the
    plots (inline SVG), every captured pose labelled, the file it wrote, no script, no NaN."""
    ok = os.path.exists(path) and f"wrote the report page to {path}" in text
    report(ok, f"{name}: --report wrote {path}", text[-2000:])
    if not ok:
        return
    page = open(path, encoding="utf-8").read()
    missing = [w for w in labels + [output, "<svg", "imucal-ble calibrate"] if w not in page]
    report(not missing and page.count("<svg") >= 3,
           f"{name}: the page has its plots ({page.count('<svg')} SVG), every pose and the file",
           f"missing {missing}")
    bad = [w for w in ("<script", 'src="http', 'href="http', "url(http", "NaN", "nan,", "inf,")
           if w in page]
    report(not bad, f"{name}: the page is self-contained and has no non-finite number",
           f"found {bad}")


def run_quit_ble(bus, py):
    name = "BLE q"
    poses = ["+z:30:2"]
    rows, _ = simulate("quit", poses, 2)
    if os.path.exists("go-q"):
        os.remove("go-q")
    bus.play(build_events(rows, {still_start(poses, 0) + 250: ("pause", "go-q")}), py)
    open("quit.json", "w").write("not a calibration, must stay\n")
    term = Terminal(["calibrate", "--address", SENSOR, "--method", "six-position", "--still-s", "5",
                     "--output", "quit-new.json", "--scan-seconds", "2"], env=bus.env)
    ok = term.wait_for(r"state: capturing \+Z up", 30)
    report(ok, f"{name}: capturing", term.text()[-2000:])
    term.key("q")
    rc = term.finish(20)
    text = term.text()
    report(rc == 1 and "key q: quit; nothing is saved" in text and
           "quit: 0 of 6 poses captured; nothing saved to quit-new.json" in text and
           not os.path.exists("quit-new.json"), f"{name}: q quits with status 1, nothing written",
           f"exit {rc}\n" + text[-2000:])
    report(term.restored(), f"{name}: the terminal is restored after q")
    term.close()
    open("go-q", "w").close()
    # SIGTERM in the middle: the terminal is restored, nothing saved.
    bus.play(build_events(rows, {still_start(poses, 0) + 250: ("pause", "go-q2")}), py)
    term = Terminal(["calibrate", "--address", SENSOR, "--method", "six-position", "--still-s", "5",
                     "--output", "quit-new.json", "--scan-seconds", "2"], env=bus.env)
    ok = term.wait_for(r"state: capturing \+Z up", 30)
    raw_mode = not term.restored()
    term.proc.send_signal(signal.SIGTERM)
    rc = term.finish(20)
    text = term.text()
    report(ok and raw_mode and rc == 1 and "session incomplete (interrupted): 0 of 6 poses captured"
           in text and not os.path.exists("quit-new.json") and term.restored(),
           "BLE SIGTERM: raw keys while running; stops, nothing saved, terminal restored",
           f"exit {rc}, raw while running {raw_mode}\n" + text[-2000:])
    term.close()
    open("go-q2", "w").close()
    # The output over the recording, a device or a link is refused before anything is read.
    for args, text_ in (
            (["--output", "same.json", "--record", "same.json"], "is the same file as --record"),
            (["--output", "/dev/null"], "'/dev/null' is a device"),
            (["--output", "quit.json"], "'quit.json' exists and is not a calibration file"),
            (["--output", "new.json", "--report", "new.json"], "needs its own file name"),
            (["--output", "new.json", "--record", "rec.csv", "--report", "rec.csv"],
             "needs its own file name")):
        r = subprocess.run([exe, "calibrate", "--address", SENSOR, *args], env=bus.env,
                           capture_output=True, text=True, timeout=20)
        report(r.returncode == 1 and text_ in r.stderr, f"refused: {' '.join(args)}",
               r.stdout + r.stderr)
    r = subprocess.run([exe, "calibrate", "--address", SENSOR, "--output", "new.json", "--report",
                        "page.html", "--report-max-s", "0"], env=bus.env, capture_output=True,
                       text=True, timeout=20)
    report(r.returncode not in (0, 1) and "--report-max-s" in r.stderr and
           not os.path.exists("page.html"),
           "refused: --report-max-s 0 (a usage error naming the option)", r.stdout + r.stderr)
    os.symlink("elsewhere.json", "link.json")
    r = subprocess.run([exe, "calibrate", "--address", SENSOR, "--output", "link.json"],
                       env=bus.env, capture_output=True, text=True, timeout=20)
    report(r.returncode == 1 and "'link.json' is a symbolic link" in r.stderr and
           not os.path.exists("elsewhere.json"), "refused: --output over a symbolic link",
           r.stdout + r.stderr)
    report(open("quit.json").read() == "not a calibration, must stay\n",
           "the file that is not a calibration is untouched")


def run_six_position_serial():
    name = "serial six-position (counts)"
    rows, truth = simulate("ser", SIX_POSES, 29)
    events = build_events(rows, six_position_marks(SIX_POSES, False))
    for f in ("go-r", "go-space", "go-c"):
        if os.path.exists(f):
            os.remove(f)
    player = SerialPlayer(events)
    term = Terminal(["calibrate", "--device", player.device, "--method", "six-position",
                     "--still-s", "2", "--input-units", "counts", "--output", "ser.json"])
    player.start()
    drive(term, SIX_HANDSHAKES, name)
    rc = term.finish(90)
    player.stop = True
    text = term.text()
    open("ser-output.txt", "w").write(text)
    report(rc == 0 and "saved accelerometer calibration to ser.json" in text,
           f"{name}: done, saved, exit 0", f"exit {rc}\n" + text[-3000:])
    common_checks(name, text, False)
    if os.path.exists("ser.json"):
        want_S, want_b = truth_in(truth, "counts")
        check_truth(name, text, "ser.json", want_S, want_b)
    report(term.restored(), f"{name}: the terminal is back in canonical mode with echo")
    term.close()


def run_procedure_serial(name, procedure, method, extra, seed):
    """A whole simulated procedure (`imucal simulate --procedure P`) over serial, no keys."""
    rows, truth = simulate(name, [], seed, procedure)
    player = SerialPlayer(build_events(rows, {}, 13))
    term = Terminal(["calibrate", "--device", player.device, "--method", method, "--output",
                     name + ".json", *extra])
    player.start()
    rc = term.finish(120)
    player.stop = True
    text = term.text()
    open(name + "-output.txt", "w").write(text)
    report(rc == 0 and f"calibration to {name}.json" in text and
           f"AFTER calibration (g, {method})" in text,
           f"serial {method}: the simulated procedure completes, table printed, saved",
           f"exit {rc}\n" + text[-4000:])
    term.close()
    return text, truth


validate_output = testlib.validate_output


def run_json_serial():
    """--json over serial (pipes, no terminal): stdout holds the result object alone and
    validates (cmake/schema/ble-calibrate.schema.json); the status display, the table and
    the messages are on stderr. Failures: the error object on stdout, exit 1 (2 for usage)."""
    name = "serial gram-schmidt --json"
    poses = ["+x:4:2", "+y:4:2", "+z:4:2"]
    rows, truth = simulate("js", poses, 8)
    player = SerialPlayer(build_events(rows, {}))
    player.start()
    r = subprocess.run([exe, "calibrate", "--device", player.device, "--method", "gram-schmidt",
                        "--still-s", "2", "--output", "js.json", "--record", "js-raw.csv",
                        "--status-interval", "0.2", "--json"], stdin=subprocess.DEVNULL,
                       capture_output=True, text=True, timeout=60)
    player.stop = True
    open("js-stdout.json", "w").write(r.stdout)
    open("js-stderr.txt", "w").write(r.stderr)
    try:
        doc = json.loads(r.stdout)
    except ValueError:
        doc = None
    report(r.returncode == 0 and isinstance(doc, dict) and doc.get("command") == "calibrate",
           f"{name}: exit 0, stdout is one JSON object", f"exit {r.returncode}\n{r.stdout[-2000:]}"
           f"\n{r.stderr[-2000:]}")
    if not isinstance(doc, dict):
        return
    ok, why = validate_output("js-stdout.json", "--command", "calibrate", "--schema",
                              "ble-calibrate", "--no-error")
    report(ok, f"{name}: the result validates against ble-calibrate.schema.json", why)
    report("imucal-ble calibrate (gram-schmidt)" in r.stderr and "tilt [" in r.stderr and
           "BEFORE calibration (raw, g)" in r.stderr and
           "saved accelerometer calibration to js.json" in r.stderr,
           f"{name}: the status blocks, the table and the saved message are on stderr",
           r.stderr[-3000:])
    report("keys:" not in r.stdout and "tilt" not in r.stdout and "\x1b[" not in r.stdout,
           f"{name}: no status display in stdout", r.stdout[-2000:])
    cal = json.load(open("js.json"))["accelerometer"] if os.path.exists("js.json") else {}
    report(cal.get("matrix") == doc.get("matrix") and cal.get("bias") == doc.get("bias") and
           doc.get("output") == "js.json" and doc.get("blocks") == ["accelerometer"] and
           doc.get("input_units") == "g" and doc.get("recorded") == "js-raw.csv" and
           [p["pose"] for p in doc.get("poses", [])] == ["+X up", "+Y up", "+Z up"] and
           doc.get("samples", 0) >= sum(p["raw"]["count"] for p in doc["poses"]) and
           doc.get("lost_samples") == 0,
           f"{name}: the JSON holds the saved S and b, the poses, the stream counts",
           json.dumps(doc)[:3000] + "\n" + json.dumps(cal))
    # the printed 1-sigma are the JSON's
    S, uS, b, ub = parse_result(r.stderr)
    report(len(uS) == 3 and doc.get("matrix_u") is not None and
           all(abs(doc["matrix_u"][i][j] - uS[i][j]) <= 6e-3 * uS[i][j] + 1e-15
               for i in range(3) for j in range(3)),
           f"{name}: matrix_u is the u(S) of the table", json.dumps(doc.get("matrix_u")))
    want_S, want_b = gram_schmidt_expected(*truth_in(truth, "g"))
    check_truth(name, r.stderr, "js.json", want_S, want_b)
    # Failures with --json: one error object on stdout, the message on stderr too.
    short = SerialPlayer(build_events(rows[:300], {}))  # +X only: the session cannot finish
    short.start()
    cases = [
        (["--device", short.device, "--method", "six-position", "--output", "js-inc.json",
          "--max-seconds", "3"], 1, "degenerate", "session incomplete"),
        (["--device", short.device, "--output", "/dev/null"], 1, "invalid_argument", "is a device"),
        (["--device", os.path.join(work, "no-such-tty"), "--output", "js-none.json"], 1, "io",
         "cannot open " + os.path.join(work, "no-such-tty")),
        (["--device", short.device, "--output", "js-x.json", "--still-s", "two"], 2, "usage",
         "--still-s"),
        (["--output", "js-x.json"], 2, "usage", "give the sensor"),
    ]
    for args, rc_want, code, words in cases:
        r = subprocess.run([exe, "calibrate", *args, "--json"], stdin=subprocess.DEVNULL,
                           capture_output=True, text=True, timeout=30)
        open("js-error.json", "w").write(r.stdout)
        ok, why = validate_output("js-error.json", "--command", "calibrate", "--error")
        try:
            e = json.loads(r.stdout)["error"]
        except (ValueError, KeyError, TypeError):
            e = {}
        report(ok and r.returncode == rc_want and e.get("code") == code and
               words in e.get("message", "") and words in r.stderr,
               f"{name}: {' '.join(args[-2:])}: exit {rc_want}, error object {code!r} on stdout",
               f"exit {r.returncode}\n{r.stdout}\n{r.stderr[-1500:]}\n{why}")
    short.stop = True
    report(not os.path.exists("js-inc.json") and not os.path.exists("js-none.json"),
           f"{name}: nothing written by the failed runs")


try:
    if which in ("serial", "all"):
        run_json_serial()
        run_six_position_serial()
        # Ferraris: both triads against the truth (the gyroscope's in deg/s: S 131 S_t, b_t / 131).
        text, truth = run_procedure_serial("fer", "ferraris", "ferraris",
                                           ["--still-s", "4", "--report", "fer-report.html"], 4)
        check_report_page("serial ferraris", text, "fer-report.html",
                          ["+X up", "-Z up", "turn x", "turn z", "gyroscope"], "fer.json")
        if os.path.exists("fer.json"):
            check_truth("serial ferraris", text, "fer.json", *truth_in(truth, "g"))
            g = truth["gyroscope"]
            check_truth("serial ferraris", text, "fer.json",
                        [[v * 131.0 for v in r] for r in g["matrix"]], [v / 131.0 for v in g["bias"]],
                        "gyroscope")
        # Multi-position (hand-held poses, counts): its S is upper triangular (another frame
        # than the truth's), its bias is not: within 3 of its 1-sigma of the truth's.
        text, truth = run_procedure_serial("mp", "multi-position", "multi-position",
                                           ["--still-s", "2", "--poses", "12", "--input-units",
                                            "counts"], 6)
        m = re.search(r"u\(b\) 1-sigma \(([-0-9.e]+), ([-0-9.e]+), ([-0-9.e]+)\) \(counts\)", text)
        if os.path.exists("mp.json") and m:
            ub = [float(m.group(k)) for k in (1, 2, 3)]
            b = json.load(open("mp.json"))["accelerometer"]["bias"]
            z = max(abs(b[i] - truth["accelerometer"]["bias"][i]) / ub[i] for i in range(3))
            report(z <= 3.0, f"serial multi-position: bias within 3 sigma of the truth ({z:.2f} sigma)",
                   f"{b} vs {truth['accelerometer']['bias']}, u {ub}")
        else:
            report(False, "serial multi-position: bias and its 1-sigma printed", text[-2000:])
    if which in ("ble", "all"):
        py = python_with_dbus()
        if py is None or shutil.which("dbus-daemon") is None:
            report(False, "python3 with dbus and gi, and dbus-daemon, are installed")
        else:
            bus = Bus()
            try:
                run_six_position_ble(bus, py)
                run_gram_schmidt_ble(bus, py)
                run_quit_ble(bus, py)
            finally:
                bus.close()
finally:
    pass

checks.finish()
