# SPDX-License-Identifier: MIT
"""Sends the Nexmon CSI frames of pcap captures as UDP datagrams, as nexmon_csi does, on the
captures' clock (scaled): the live system's test input.

    send_nexmon_frames.py [--speed S] CAPTURE=HOST:PORT ...

Every capture goes to its own address; frames of all captures are merged in time order. Only
the UDP payloads are sent (the pcap's Ethernet/IPv4/UDP headers as csipos export-nexmon writes
them are stripped)."""
import argparse
import socket
import struct
import time


def frames(path):
    """(time_s, payload) of every UDP frame of an Ethernet pcap with microsecond stamps."""
    data = open(path, "rb").read()
    magic, = struct.unpack_from("<I", data, 0)
    assert magic == 0xA1B2C3D4, f"{path}: not a little-endian microsecond pcap"
    offset, out = 24, []
    while offset + 16 <= len(data):
        sec, usec, incl, _ = struct.unpack_from("<IIII", data, offset)
        record = data[offset + 16: offset + 16 + incl]
        offset += 16 + incl
        if len(record) > 42 and record[12:14] == b"\x08\x00" and record[23] == 17:
            out.append((sec + usec * 1e-6, record[42:]))
    return out


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--speed", type=float, default=1.0, help="times the recorded speed")
    p.add_argument("targets", nargs="+", help="CAPTURE=HOST:PORT")
    a = p.parse_args()
    merged = []
    for k, target in enumerate(a.targets):
        path, address = target.split("=")
        host, port = address.rsplit(":", 1)
        merged += [(t, k, (host, int(port)), payload) for t, payload in frames(path)]
    merged.sort(key=lambda f: (f[0], f[1]))
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    start, t0 = time.monotonic(), merged[0][0]
    for t, _, address, payload in merged:
        wait = start + (t - t0) / a.speed - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        s.sendto(payload, address)
    print(f"sent {len(merged)} frames")


if __name__ == "__main__":
    main()
