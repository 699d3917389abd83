"""A run in the ROS 2 profile, read with tools flexlink did not write: the MCAP readers (`mcap`,
CRCs checked) and `mcap-ros2-support`, which decodes every message from the ros2msg schema the
file carries. The profile is `ros2` and every channel `cdr`; the joint names are the URDF's
(continuous joints, in order); each per-sample topic has one message per control sample (the run's
`samples`), /tf and /link_markers one per scene frame, /robot_description one, and its URDF's
links are the frames /tf gives.

    python validate_ros2.py FLEXLINK SCENARIO URDF
"""

import json
import math
import os
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

PER_SAMPLE = ["/joint_states", "/controller/hub_angle", "/controller/tip_accel", "/controller/reference", "/controller/command"]


def main() -> int:
    flexlink, scenario, urdf = sys.argv[1:4]
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "run.mcap")
        r = subprocess.run([flexlink, "run", scenario, "--profile", "ros2", "--out", out, "--json"], check=True, capture_output=True, text=True)
        samples = json.loads(r.stdout)["samples"]
        with open(out, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
            header = reader.get_header()
            assert header.profile == "ros2", header.profile
            summary = reader.get_summary()
            for ch in summary.channels.values():
                assert ch.message_encoding == "cdr", (ch.topic, ch.message_encoding)
                assert summary.schemas[ch.schema_id].encoding == "ros2msg", ch.topic
            counts, names, frames, description = {}, None, set(), None
            last_t = {}
            for schema, channel, message, decoded in reader.iter_decoded_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                assert message.log_time >= last_t.get(channel.topic, 0), channel.topic
                last_t[channel.topic] = message.log_time
                if channel.topic == "/joint_states":
                    names = names or list(decoded.name)
                    assert list(decoded.name) == names
                    assert len(decoded.position) == len(names) == len(decoded.velocity) == len(decoded.effort)
                    assert all(math.isfinite(x) for x in decoded.position)
                elif channel.topic == "/tf":
                    for t in decoded.transforms:
                        frames.add(t.child_frame_id)
                        q = t.transform.rotation
                        assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1) < 1e-9
                elif channel.topic == "/link_markers":
                    assert all(m.type == 1 and m.scale.x > 0 for m in decoded.markers)
                elif channel.topic == "/robot_description":
                    description = decoded.data
    joints = [j.get("name") for j in ET.parse(urdf).getroot().iter("joint") if j.get("type") == "continuous"]
    assert names == joints, f"/joint_states names {names}, the URDF's joints {joints}"
    for t in PER_SAMPLE:
        assert counts.get(t) == samples, f"{t}: {counts.get(t)} messages, {samples} samples"
    assert counts["/robot_description"] == 1
    assert counts["/tf"] == counts["/link_markers"] > 0
    links = {l.get("name") for l in ET.fromstring(description).iter("link")}
    assert links == frames, f"robot_description links {links}, /tf frames {frames}"
    total = sum(counts.values())
    print(f"{out}: {total} messages on {len(counts)} topics decode from their own schemas; joints {names}; {samples} samples")
    return 0


if __name__ == "__main__":
    sys.exit(main())
