"""Foxglove's messages, as the official JSON schemas describe them, from protobuf bytes.

A protobuf message is turned into the JSON form of Foxglove's schemas: every field present (proto3
defaults included), timestamps and durations as {sec, nsec}, enums as numbers, bytes as base64.
The message classes come from the FileDescriptorSet the publisher advertised (an MCAP schema
record or a WebSocket advertisement), not from code generated here.
"""

import base64
import json
import pathlib

from google.protobuf import descriptor, descriptor_pb2, descriptor_pool, message_factory


def message_class(schema_name, descriptor_set):
    """The message class named `schema_name` in a serialised FileDescriptorSet."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(descriptor_set)
    pool = descriptor_pool.DescriptorPool()
    pending = list(fds.file)
    # Add files once their dependencies are in, whatever order the set lists them.
    while pending:
        added = [f for f in pending if all(_has_file(pool, d) for d in f.dependency)]
        if not added:
            raise ValueError(f"{schema_name}: the descriptor set misses dependencies of {[f.name for f in pending]}")
        for f in added:
            pool.Add(f)
            pending.remove(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


def _has_file(pool, name):
    try:
        pool.FindFileByName(name)
        return True
    except KeyError:
        return False


_TIME = ("google.protobuf.Timestamp", "google.protobuf.Duration")


def to_json(msg):
    out = {}
    for field in msg.DESCRIPTOR.fields:
        value = getattr(msg, field.name)
        if field.is_repeated:
            out[field.name] = [_value(field, v) for v in value]
        else:
            out[field.name] = _value(field, value)
    return out


def _value(field, v):
    if field.type == descriptor.FieldDescriptor.TYPE_MESSAGE:
        if field.message_type.full_name in _TIME:
            return {"sec": v.seconds, "nsec": v.nanos}
        return to_json(v)
    if field.type == descriptor.FieldDescriptor.TYPE_BYTES:
        return base64.b64encode(v).decode()
    return v


def official_schemas(folder):
    """The official JSON schemas, by schema name (foxglove.SceneUpdate, ...), from `folder`."""
    schemas = {}
    for p in pathlib.Path(folder).glob("*.json"):
        s = json.loads(p.read_text())
        schemas[s["title"]] = s
    if not schemas:
        raise SystemExit(f"no JSON schemas in {folder}")
    return schemas
