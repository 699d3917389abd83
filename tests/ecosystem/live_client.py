"""A Foxglove WebSocket client against `flexlink run --live`, on loopback.

Starts the run (any free port, waiting up to 10 s for a subscription), connects with the SDK's
subprotocol, reads the advertised channels, subscribes to /tf and /control, decodes their messages
with the advertised schemas (/tf: the protobuf descriptor set, validated against the official JSON
schema; /control: JSON, validated against its advertised JSON schema), and requires the server to
close the connection and the process to exit 0 by itself, within a bound.

usage: live_client.py FLEXLINK_BINARY SCENARIO OFFICIAL_SCHEMA_DIR
"""

import asyncio
import base64
import json
import re
import struct
import subprocess
import sys
import time

import jsonschema
import websockets

from foxglove_json import message_class, official_schemas, to_json

SPEED = 4.0
BOUND_SECS = 60.0


async def client(port, official):
    uri = f"ws://127.0.0.1:{port}"
    async with websockets.connect(uri, subprotocols=["foxglove.sdk.v1"], max_size=None) as ws:
        if ws.subprotocol != "foxglove.sdk.v1":
            raise SystemExit(f"server chose subprotocol {ws.subprotocol}")
        channels = {}
        server_info = None
        while "/tf" not in channels or "/control" not in channels:
            msg = json.loads(await asyncio.wait_for(ws.recv(), 10))
            if msg["op"] == "serverInfo":
                server_info = msg
            elif msg["op"] == "advertise":
                for c in msg["channels"]:
                    channels[c["topic"]] = c
        print(f"server {server_info and server_info.get('name')!r} advertises {sorted(channels)}")
        tf, control = channels["/tf"], channels["/control"]
        assert tf["encoding"] == "protobuf" and tf["schemaName"] == "foxglove.FrameTransforms", tf
        assert control["encoding"] == "json" and control["schemaEncoding"] == "jsonschema", control
        decoders = {
            1: ("/tf", message_class(tf["schemaName"], base64.b64decode(tf["schema"])),
                jsonschema.Draft7Validator(official[tf["schemaName"]])),
            2: ("/control", None, jsonschema.Draft7Validator(json.loads(control["schema"]))),
        }
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": 1, "channelId": tf["id"]}, {"id": 2, "channelId": control["id"]}]}))
        got = {"/tf": 0, "/control": 0}
        times = {"/tf": [], "/control": []}
        try:
            async for frame in ws:
                if isinstance(frame, str) or frame[0] != 1:
                    continue  # JSON status messages and time broadcasts
                sub, log_time = struct.unpack_from("<IQ", frame, 1)
                topic, cls, validator = decoders[sub]
                payload = frame[13:]
                doc = to_json(cls.FromString(payload)) if cls else json.loads(payload)
                validator.validate(doc)
                got[topic] += 1
                times[topic].append(log_time)
        except websockets.ConnectionClosed:
            pass
        print(f"decoded and validated {got['/tf']} /tf and {got['/control']} /control messages")
        for topic, n in got.items():
            if n == 0:
                raise SystemExit(f"no {topic} message arrived")
            if times[topic] != sorted(times[topic]):
                raise SystemExit(f"{topic}: log times go back")
        return got


def main(binary, scenario, schema_dir):
    official = official_schemas(schema_dir)
    t0 = time.monotonic()
    proc = subprocess.Popen(
        [binary, "run", scenario, "--no-mcap", "--live", "127.0.0.1:0", "--live-wait", "10",
         "--speed", str(SPEED)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        port = None
        for line in proc.stderr:
            m = re.search(r"live view on ws://127\.0\.0\.1:(\d+)", line)
            if m:
                port = int(m.group(1))
                break
        if port is None:
            raise SystemExit(f"no live view address on stderr; exit {proc.wait()}")
        asyncio.run(asyncio.wait_for(client(port, official), BOUND_SECS))
        code = proc.wait(timeout=BOUND_SECS)
        if code != 0:
            raise SystemExit(f"flexlink exited {code}: {proc.stderr.read()}")
        print(f"server closed and flexlink exited 0 after {time.monotonic() - t0:.2f} s")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


if __name__ == "__main__":
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    main(*sys.argv[1:])
