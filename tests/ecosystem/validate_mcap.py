"""Every message of a run MCAP against its schema: Foxglove's messages (foxglove.*) against the
official JSON schemas of @foxglove/schemas, decoded with the descriptor set the file carries;
flexlink's JSON topics against the JSON schemas the file carries. CRCs are checked.

usage: validate_mcap.py RUN.mcap OFFICIAL_SCHEMA_DIR
"""

import collections
import json
import sys

import jsonschema
from mcap.reader import make_reader

from foxglove_json import message_class, official_schemas, to_json


def main(path, schema_dir):
    official = official_schemas(schema_dir)
    validators, classes = {}, {}
    counts = collections.Counter()
    last_scene = None
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f, validate_crcs=True).iter_messages():
            if channel.id not in validators:
                if schema.name.startswith("foxglove."):
                    if channel.message_encoding != "protobuf" or schema.encoding != "protobuf":
                        raise SystemExit(f"{channel.topic}: {schema.name} as {channel.message_encoding}")
                    classes[channel.id] = message_class(schema.name, schema.data)
                    validators[channel.id] = jsonschema.Draft7Validator(official[schema.name])
                else:
                    if channel.message_encoding != "json" or schema.encoding != "jsonschema":
                        raise SystemExit(f"{channel.topic}: {channel.message_encoding} with {schema.encoding}")
                    validators[channel.id] = jsonschema.Draft7Validator(json.loads(schema.data))
            if channel.id in classes:
                doc = to_json(classes[channel.id].FromString(message.data))
            else:
                doc = json.loads(message.data)
            errors = list(validators[channel.id].iter_errors(doc))
            if errors:
                e = errors[0]
                raise SystemExit(
                    f"{path}: {channel.topic} ({schema.name}) at {message.log_time} ns fails its schema: "
                    f"{e.message} at {'/'.join(map(str, e.absolute_path))} ({len(errors)} errors)"
                )
            counts[(channel.topic, schema.name)] += 1
            if schema.name == "foxglove.SceneUpdate":
                last_scene = (validators[channel.id], doc)
    foxglove = [k for k in counts if k[1].startswith("foxglove.")]
    if not foxglove or last_scene is None:
        raise SystemExit(f"{path}: no foxglove.SceneUpdate messages")
    # The check can fail: an entity without its (required) metadata list is refused.
    validator, doc = last_scene
    del doc["entities"][0]["metadata"]
    if validator.is_valid(doc):
        raise SystemExit("the official SceneUpdate schema accepted an entity without metadata")
    for (topic, name), n in sorted(counts.items()):
        print(f"{path}: {topic} {name}: {n} messages valid")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2])
