"""Per channel of an MCAP recording: messages, raw bytes, and bytes when that channel's
messages alone are compressed with zstd level 1 (BENCHMARKS.md, "MCAP recordings").

    python3 crates/mcap/bench/channel_sizes.py RUN.mcap     (needs mcap and zstandard)
"""

import collections
import sys

import zstandard
from mcap.reader import make_reader

counts, data = collections.Counter(), collections.defaultdict(list)
with open(sys.argv[1], "rb") as f:
    for _, channel, message in make_reader(f).iter_messages():
        counts[channel.topic] += 1
        data[channel.topic].append(message.data)
print("| channel | messages | raw | zstd |\n|---|---|---|---|")
for topic, parts in sorted(data.items(), key=lambda kv: -sum(map(len, kv[1]))):
    raw = b"".join(parts)
    packed = zstandard.ZstdCompressor(level=1).compress(raw)
    print(f"| `{topic}` | {counts[topic]:,} | {len(raw):,} B | {len(packed):,} B |")
