"""Reads an MCAP file with the `mcap` PyPI package (no cosim code) and
prints, as one JSON object: the message count per topic, each topic's
schema name and encodings, the metadata records, and every message of the
topics named on the command line (decoded JSON, with its log time in ns; floats as
their shortest round-trip text).

Usage: read_mcap.py FILE.mcap [TOPIC...]
"""

import json
import sys

from mcap.reader import make_reader


def text_floats(v):
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, dict):
        return {k: text_floats(x) for k, x in v.items()}
    if isinstance(v, list):
        return [text_floats(x) for x in v]
    return v


def main() -> int:
    path, topics = sys.argv[1], set(sys.argv[2:])
    out = {"counts": {}, "channels": {}, "metadata": {}, "messages": {t: [] for t in topics}}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            out["counts"][channel.topic] = out["counts"].get(channel.topic, 0) + 1
            out["channels"][channel.topic] = {
                "schema": schema.name,
                "schema_encoding": schema.encoding,
                "message_encoding": channel.message_encoding,
                "schema_json": json.loads(schema.data),
            }
            if channel.topic in topics:
                m = json.loads(message.data)
                m["_log_time"] = message.log_time
                out["messages"][channel.topic].append(m)
        for md in reader.iter_metadata():
            out["metadata"][md.name] = dict(md.metadata)
        summary = reader.get_summary()
        out["compression"] = sorted({c.compression for c in summary.chunk_indexes}) if summary else []
    # Floats as their shortest round-trip text, so the reader parses them exactly.
    json.dump(text_floats(out), sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
