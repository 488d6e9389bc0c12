"""An independent Python implementation of examples/ble/PROTOCOL.md (packets,
CRC-16, COBS) and the scripted sample sequences of the BLE and serial tests."""
import struct

SERVICE_UUID = "8e65ca46-d625-4273-9273-8767bf7d0001"
CHAR_UUID = "8e65ca46-d625-4273-9273-8767bf7d0002"
HEADER = struct.Struct("<BBHBBBB")
SAMPLE = struct.Struct("<I7h")
FLAG_START = 0x01


def sample(i):
    """Register values of sample i: (t_us, (ax, ay, az), (gx, gy, gz), temp). 100 Hz."""
    t = (1_000_000 + 10_000 * i) & 0xFFFFFFFF
    acc = (120 + i % 7 - 3, -250 + i % 5 - 2, 16384 + 410 + i % 3 - 1)
    gyr = (26 + i % 3, -13, 5 - i % 2)
    return t, acc, gyr, -1200 + i % 4


def packet(first, n, flags=0, afs=0, gfs=0, version=1, seq=None):
    """Samples first..first+n-1; `seq` overrides the header's sequence number (a board
    whose counter is wrong), the device times stay those of the samples."""
    seq = first if seq is None else seq
    out = HEADER.pack(version, flags, seq & 0xFFFF, afs, gfs, n, 0)
    for i in range(first, first + n):
        t, a, g, temp = sample(i)
        out += SAMPLE.pack(t, *a, *g, temp)
    return out


def crc16(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def cobs(data):
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out)


def serial_frame(pk, corrupt=False):
    c = crc16(pk)
    body = bytearray(pk + bytes([c & 0xFF, c >> 8]))
    if corrupt:
        body[10] ^= 0x04
    return cobs(bytes(body)) + b"\x00"


# The BLE script: ("packet", bytes) notifications and ("disconnect",) events.
# Good samples and the losses the reader must report are listed beside it.
def ble_script():
    ev, good = [], []

    def ok(first, flags=0):
        ev.append(("packet", packet(first, 3, flags)))
        good.extend(range(first, first + 3))

    ok(0, FLAG_START)
    for f in range(3, 18, 3):
        ok(f)
    # 18..23 never sent (gap of 6)
    ok(24)
    ev.append(("packet", packet(27, 3)[:-5]))            # truncated (its 3 samples lost)
    ok(30)
    ev.append(("packet", packet(33, 3) + b"\x00" * 4))   # oversized
    ev.append(("packet", packet(36, 3, version=2)))      # wrong version
    ok(39)
    ok(42)
    ev.append(("disconnect",))                            # 45..50 sampled during the outage
    ok(51)
    ok(54)
    ok(57)
    return ev, good, {"lost": 21, "gaps": 4, "rejected": 3}


# Calibration of the tests: accelerometer in g, gyroscope in deg/s.
CAL_S = [[1.01, 0.002, 0.0], [0.0, 0.99, -0.003], [0.001, 0.0, 1.005]]
CAL_B = [0.007, -0.015, 0.025]
GYRO_B = [0.2, -0.1, 0.04]


def calibration_json():
    import json
    eye = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    return json.dumps({"format": "imucal-calibration", "version": 1,
                       "accelerometer": {"matrix": CAL_S, "bias": CAL_B, "gravity": 1.0,
                                         "method": "test"},
                       "gyroscope": {"matrix": eye, "bias": GYRO_B, "gravity": 1.0,
                                     "method": "test"}})


def expected_row(i):
    """(t_s, seq, raw..., calibrated accel g, calibrated gyro dps) of sample i."""
    t, a, g, temp = sample(i)
    ag = [v / 16384.0 for v in a]
    gd = [v / 131.0 for v in g]
    ca = [sum(CAL_S[r][k] * (ag[k] - CAL_B[k]) for k in range(3)) for r in range(3)]
    cg = [gd[k] - GYRO_B[k] for k in range(3)]
    return t, a, g, temp, ca, cg


def check_csv(path, indices, report, name):
    """Checks the recorded CSV holds exactly the samples `indices` in order."""
    import csv
    rows = list(csv.DictReader(open(path)))
    if len(rows) != len(indices):
        report(False, f"{name}: {len(rows)} rows, expected {len(indices)}")
        return rows
    worst = 0.0
    for row, i in zip(rows, indices):
        t, a, g, temp, ca, cg = expected_row(i)
        if int(row["seq"]) != i or abs(float(row["t_s"]) - t * 1e-6) > 1e-9:
            report(False, f"{name}: row for sample {i} has seq {row['seq']} t {row['t_s']}")
            return rows
        raw = [int(row[k]) for k in ("ax_raw", "ay_raw", "az_raw", "gx_raw", "gy_raw", "gz_raw",
                                     "temp_raw")]
        if raw != list(a) + list(g) + [temp]:
            report(False, f"{name}: raw values of sample {i}: {raw}")
            return rows
        cal = [float(row[k]) for k in ("ax_g", "ay_g", "az_g", "gx_dps", "gy_dps", "gz_dps")]
        worst = max(worst, max(abs(x - y) for x, y in zip(cal, ca + cg)))
    report(worst < 1e-7, f"{name}: every good sample present, in order, raw exact, "
                         f"calibrated within 1e-7 (worst {worst:.2e})")
    return rows
