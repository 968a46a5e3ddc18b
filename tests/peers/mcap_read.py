"""Reads an MCAP file with the Python `mcap` package, an implementation independent of the
Rust crate furrow writes with; prints what it found as JSON for tests/run_mcap.rs.

usage: mcap_read.py FILE whole|partial
  whole:   every message through the indexed reader, the summary's counts, the schemas and
           whether log times never go back
  partial: a cut file read as a stream: the messages before the cut, and whether the reader
           then raised its error
"""
import json
import sys

from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader


def whole(f):
    reader = make_reader(f)
    summary = reader.get_summary()
    counts, schemas, last, in_order = {}, {}, 0, True
    for schema, channel, message in reader.iter_messages():
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        schemas[channel.topic] = schema.name
        json.loads(message.data)
        in_order = in_order and message.log_time >= last
        last = message.log_time
    summary_counts = {
        summary.channels[c].topic: n
        for c, n in summary.statistics.channel_message_counts.items()
    }
    return {"counts": counts, "summary_counts": summary_counts, "schemas": schemas,
            "in_time_order": in_order}


def partial(f):
    n, error = 0, False
    try:
        for _schema, _channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
            json.loads(message.data)
            n += 1
    except (McapError, EOFError, ValueError):
        error = True
    return {"messages": n, "error": error}


def main():
    path, mode = sys.argv[1], sys.argv[2]
    with open(path, "rb") as f:
        print(json.dumps(whole(f) if mode == "whole" else partial(f)))


if __name__ == "__main__":
    main()
