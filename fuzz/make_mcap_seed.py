#!/usr/bin/env python3
"""Makes the MCAP seeds of fuzz/corpus/mcap/ from a real run's recording:

    target/release/wec run assets/scenarios/thesis/ch3-case2.toml --out /tmp/seedrun \
        --set simulation.duration_s=2 --set simulation.window_s=1 \
        --set simulation.ramp_s=0.5 --set simulation.output_interval_s=0.05
    python3 fuzz/make_mcap_seed.py /tmp/seedrun/run.mcap fuzz/corpus/mcap

The run rewritten with its metadata, /wec/summary and the first few /wec/signals
messages, uncompressed in 1 KiB chunks (run.mcap: mutations then reach the records, not
zstd frames) and zstd-compressed (run_zstd.mcap). Needs the `mcap` package from PyPI.
"""
import os
import sys

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer


def rewrite(src, dst, max_signals, compression, chunk_size):
    with open(src, "rb") as f, open(dst, "wb") as o:
        r = make_reader(f)
        w = Writer(o, chunk_size=chunk_size, compression=compression)
        w.start(profile="", library="wec-twin fuzz seed")
        for m in r.iter_metadata():
            w.add_metadata(m.name, dict(m.metadata))
        channels = {}
        signals = 0
        for schema, channel, msg in r.iter_messages(log_time_order=False):
            if channel.topic not in ("/wec/signals", "/wec/summary"):
                continue
            if channel.topic == "/wec/signals":
                signals += 1
                if signals > max_signals:
                    continue
            if channel.id not in channels:
                sid = w.register_schema(schema.name, schema.encoding, schema.data)
                channels[channel.id] = w.register_channel(
                    channel.topic, channel.message_encoding, sid, dict(channel.metadata)
                )
            w.add_message(channels[channel.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        w.finish()


if __name__ == "__main__":
    src, out = sys.argv[1], sys.argv[2]
    rewrite(src, os.path.join(out, "run.mcap"), 5, CompressionType.NONE, 1024)
    rewrite(src, os.path.join(out, "run_zstd.mcap"), 3, CompressionType.ZSTD, 4096)
