#!/usr/bin/env python3
"""Writes the seed inputs of the BLE fuzz targets (tests/fuzz/README.md) from
tests/ble/imucal_packets.py, the independent Python implementation of
examples/ble/PROTOCOL.md.

  ble_packet/: packet streams as records [n][n bytes] (fuzz_ble_packet.cpp)
  cobs/:       serial byte streams of COBS frames with their 0x00 delimiters

Usage: tests/fuzz/make_ble_seeds.py [corpus dir]  (default: tests/fuzz/corpus)
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(HERE, "..", "ble"))
import imucal_packets as ip  # noqa: E402


def records(packets):
    out = bytearray()
    for p in packets:
        assert len(p) <= 255
        out += bytes([len(p)]) + p
    return bytes(out)


def main():
    corpus = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "corpus")
    pk_dir = os.path.join(corpus, "ble_packet")
    cobs_dir = os.path.join(corpus, "cobs")
    os.makedirs(pk_dir, exist_ok=True)
    os.makedirs(cobs_dir, exist_ok=True)

    def put(d, name, data):
        with open(os.path.join(d, name), "wb") as f:
            f.write(data)

    # The BLE test's script: gaps, a truncated, an oversized and a wrong-version packet.
    ev, _, _ = ip.ble_script()
    script = [e[1] for e in ev if e[0] == "packet"]
    put(pk_dir, "ble_script.bin", records(script))
    # A clean stream: stream start, full packets of 13 samples, every range code.
    put(pk_dir, "full_packets_ranges.bin",
        records([ip.packet(0, 13, ip.FLAG_START, 0, 0)] +
                [ip.packet(13 * k, 13, 0, k % 4, (k + 1) % 4) for k in range(1, 5)]))
    # A restart (the board rebooted) and a sequence wrap past 65535.
    put(pk_dir, "restart_and_seq_wrap.bin",
        records([ip.packet(65530, 4, ip.FLAG_START), ip.packet(65534, 4),
                 ip.packet(2, 1), ip.packet(0, 2, ip.FLAG_START), ip.packet(2, 2)]))
    # The same packet three times (out of order, then the resync).
    p = ip.packet(100, 2, ip.FLAG_START)
    put(pk_dir, "repeated_packet_resync.bin", records([p, p, p, p, ip.packet(102, 2)]))
    # Device clock wrap: samples near 2^32 us (sample() wraps at i = 429397).
    put(pk_dir, "device_clock_wrap.bin",
        records([ip.packet(429390, 5, ip.FLAG_START), ip.packet(429395, 5)]))
    # Header-only, empty and bad-count packets.
    put(pk_dir, "short_and_bad_count.bin",
        records([b"", ip.packet(0, 1)[:8], ip.HEADER.pack(1, 0, 0, 0, 0, 14, 0) + b"\x11" * 18 * 13,
                 ip.HEADER.pack(1, 0, 0, 4, 7, 1, 0) + b"\x22" * 18]))

    # Serial streams.
    frames = [ip.serial_frame(ip.packet(3 * k, 3, ip.FLAG_START if k == 0 else 0)) for k in range(4)]
    put(cobs_dir, "serial_stream.bin", b"".join(frames))
    put(cobs_dir, "serial_corrupt_crc_resync.bin",
        b"\x00\x00" + frames[0] + ip.serial_frame(ip.packet(3, 3), corrupt=True) + b"\x00" + frames[2])
    put(cobs_dir, "serial_full_packet.bin",
        ip.serial_frame(ip.packet(0, 13, ip.FLAG_START)) + ip.serial_frame(ip.packet(13, 13)))
    put(cobs_dir, "cut_frame_and_noise.bin", frames[0][:40] + b"\x00\x05\xff\xff\x01" + frames[1])
    # A 300-byte run without zeros (a full 254-byte COBS block and more).
    put(cobs_dir, "long_run_no_zeros.bin", ip.cobs(bytes(range(1, 256)) + bytes(range(1, 46))) + b"\x00")
    print("seeds written to", corpus)


if __name__ == "__main__":
    main()
