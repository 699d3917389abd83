#!/usr/bin/env python3
"""A stand-in for the emulator that answers like a broken target, for the host's refusals.

Run as FLEXLINK_QEMU with FAKE_TARGET set to what goes wrong:
  bad-checksum  the first answer's checksum is wrong
  nan-command   configured fine, then a reply whose command is NaN
  wrong-kind    a FACTS frame where READY is due
  exit          exits with status 3 after the configuration, saying why on stderr
"""
import os
import struct
import sys

SYNC, READY, REPLY, FACTS = 0xA5, 0x81, 0x82, 0x83


def crc16(data, crc=0xFFFF):
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def frame(kind, payload, corrupt=False):
    body = bytes([kind]) + struct.pack("<H", len(payload)) + payload
    crc = crc16(body) ^ (0x0001 if corrupt else 0)
    return bytes([SYNC]) + body + struct.pack("<H", crc)


def read_frame(inp):
    while inp.read(1) != bytes([SYNC]):
        pass
    kind = inp.read(1)[0]
    (n,) = struct.unpack("<H", inp.read(2))
    inp.read(n + 2)
    return kind


def main():
    mode = os.environ.get("FAKE_TARGET", "")
    inp, out = sys.stdin.buffer, sys.stdout.buffer
    read_frame(inp)  # the configuration
    ready = struct.pack("<II", 3206, 0)
    if mode == "bad-checksum":
        out.write(frame(READY, ready, corrupt=True))
    elif mode == "wrong-kind":
        out.write(frame(FACTS, ready))
    elif mode == "exit":
        sys.stderr.write("fake target: gave up\n")
        sys.exit(3)
    else:
        out.write(frame(READY, ready))
    out.flush()
    read_frame(inp)  # the first sample
    reply = struct.pack("<23f", *([float("nan")] + [0.0] * 22)) + bytes([0, 0, 0]) + struct.pack("<III", 0, 0, 0)
    out.write(frame(REPLY, reply))
    out.flush()
    inp.read()


if __name__ == "__main__":
    main()
