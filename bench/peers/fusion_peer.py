#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Python peer of `csipos fusion-service` (bench/run_live_bench.sh), as a competent user would
write it with paho-mqtt and NumPy: subscribe to a site's reports (QoS 1), decode each with
struct and np.frombuffer, group a device's reports by sequence number until every expected AP
has reported, fuse with Gaussian conflation (per axis, inverse-variance weights, the same 1e-6
floor), publish the position as JSON (QoS 1). No tracking (the service runs with --no-track).
Exits after --idle-exit seconds without a report and prints one JSON line: reports, positions,
and reports/s from the first report to the last position."""
import argparse
import json
import struct
import time

import numpy as np
import paho.mqtt.client as mqtt
from paho.mqtt.packettypes import PacketTypes
from paho.mqtt.properties import Properties

HEAD = struct.Struct("<3sBBBHdIQ")


def decode(payload):
    magic, version, dims, num_tx, flags, time_s, sequence, model_id = HEAD.unpack_from(payload, 0)
    if magic != b"CSR" or version not in (1, 2) or dims not in (2, 3) or not 1 <= num_tx <= 8:
        return None
    at = HEAD.size + (8 if version == 2 else 0)  # version 2: the grid id follows the model id
    names = []
    for _ in range(3):
        n = payload[at]
        names.append(payload[at + 1:at + 1 + n].decode("ascii"))
        at += 1 + n
    tri = dims * (dims + 1) // 2
    per_tx = 1 + 8 * (dims + tri)
    block = np.frombuffer(payload, np.uint8, num_tx * per_tx, at).reshape(num_tx, per_tx)
    values = block[:, 1:].copy().view("<f8")               # [num_tx, dims + tri]
    diag = np.cumsum([0] + [dims - i for i in range(dims - 1)])  # upper-triangle indices of the diagonal
    return names, time_s, sequence, values[:, :dims], values[:, dims + diag]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--site", required=True)
    ap.add_argument("--aps", nargs="+", required=True)
    ap.add_argument("--idle-exit", type=float, default=1.0)
    ap.add_argument("--client-id", default="csipos-fusion-peer")
    ap.add_argument("--wait-first", type=float, default=60.0, help="how long to wait for the first report [s]")
    args = ap.parse_args()
    expected = set(args.aps)
    open_sets = {}
    state = {"reports": 0, "positions": 0, "first": None, "last_position": None, "last_report": time.monotonic()}

    def on_message(client, userdata, msg):
        now = time.monotonic()
        state["last_report"] = now
        if state["first"] is None:
            state["first"] = now
        got = decode(msg.payload)
        if got is None:
            return
        (site, ap_name, device), time_s, sequence, mean, var = got
        state["reports"] += 1
        key = (device, sequence)
        entry = open_sets.setdefault(key, {})
        entry[ap_name] = (time_s, mean, var)
        if expected <= entry.keys():
            del open_sets[key]
            means = np.concatenate([e[1] for e in entry.values()])
            w = 1.0 / np.maximum(np.concatenate([e[2] for e in entry.values()]), 1e-6)
            x = (means * w).sum(0) / w.sum(0)
            text = json.dumps({"v": 1, "site": site, "device": device, "sequence": sequence,
                               "time_s": min(e[0] for e in entry.values()), "position": x.tolist(),
                               "covariance": np.diag(1.0 / w.sum(0)).ravel().tolist(), "aps": sorted(entry)})
            client.publish(f"csipos/v1/{site}/positions/{device}", text, qos=1)
            state["positions"] += 1
            state["last_position"] = time.monotonic()

    c = mqtt.Client(client_id=args.client_id, protocol=mqtt.MQTTv5)
    c.on_message = on_message
    # A persistent session, as the service's: the broker queues the reports while it is away.
    props = Properties(PacketTypes.CONNECT)
    props.SessionExpiryInterval = 3600
    c.connect("127.0.0.1", args.port, clean_start=False, properties=props)
    c.subscribe(f"csipos/v1/{args.site}/reports/#", qos=1)
    c.loop_start()
    print("fusion_peer: listening", flush=True)
    started = time.monotonic()
    while (state["first"] is None and time.monotonic() - started < args.wait_first) or time.monotonic() - state["last_report"] < args.idle_exit:
        time.sleep(0.05)
    c.loop_stop()
    c.disconnect()
    span = (state["last_position"] or 0) - (state["first"] or 0)
    print(json.dumps({"reports": state["reports"], "positions": state["positions"], "seconds": span,
                      "reports_per_s": state["reports"] / span if span > 0 else 0.0}))


if __name__ == "__main__":
    main()
