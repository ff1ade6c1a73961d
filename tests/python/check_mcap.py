"""Reads a pivot MCAP recording with the `mcap` and `mcap-ros2-support` packages (an
independent reader of the format and of ROS 2's CDR) and checks it against the run's
log.csv.

Usage: python3 check_mcap.py RUN.mcap LOG.csv [--cut | --killed] [--same-as OTHER.mcap] [--wall-clock]
Checks: every message reads; every ROS 2 message decodes; /joint_commands equals log.csv's
q_cmd/dq_cmd and /joint_states its q_meas/dq_meas (or the command on the ideal plant) to
the last digit; every channel is CDR; /pivot/period's rcm_error_m (and rcm_measured_m) equals the log's; /pivot/events are counted by
name and phase ("watchdog:start": 1); at every
period /tf with /tf_static connects base_link to tool_tip_link. With --cut the file may
end without its summary (cut by a signal) and the log may hold more rows than the file.
With --killed the process was killed outright (SIGKILL): the file ends in the chunk being
written, with no summary or footer, and is read as a stream up to its last complete chunk
(at least one); the log's complete rows and the file's periods are compared as far as both
go.
With --same-as every message but /tf's and /pivot/trocar/wrench's must equal OTHER's byte
for byte (an export beside the live recording: the log holds neither the cannula's pose nor
the body wall's wrench).
With --wall-clock (a tele-op session) every period's publish time is the wall clock of the
last hour while its log time stays the simulated time.
Prints a JSON line of counts.
"""
import csv
import json
import sys
import time

from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory


def killed_messages(f, ended):
    """(schema, channel, message) of a file read as a stream until a record does not read
    (the chunk a killed writer had not finished); `ended` gets the reason."""
    schemas, channels = {}, {}
    try:
        for record in StreamReader(f).records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels[record.channel_id]
                yield schemas[channel.schema_id], channel, record
    except Exception as e:  # the unfinished chunk: its length is still the placeholder
        ended.append(f"{type(e).__name__}: {e}")


def read_log(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    return header, rows[1:]


def columns(header, prefix):
    return [i for i, h in enumerate(header) if h.startswith(prefix + ".")]


def connected(static, moving, root="base_link", leaf="tool_tip_link"):
    parent = dict(static)
    parent.update(moving)
    node, seen = leaf, set()
    while node != root:
        if node in seen or node not in parent:
            return False
        seen.add(node)
        node = parent[node]
    return True


def main():
    mcap_path, log_path = sys.argv[1], sys.argv[2]
    cut = "--cut" in sys.argv[3:]
    killed = "--killed" in sys.argv[3:]
    header, rows = read_log(log_path)
    if killed:
        rows = [r for r in rows if len(r) == len(header)]
    ended = []
    q_cmd, dq_cmd = columns(header, "q_cmd"), columns(header, "dq_cmd")
    q_meas, dq_meas = columns(header, "q_meas"), columns(header, "dq_meas")
    if not q_meas:
        q_meas, dq_meas = q_cmd, dq_cmd
    rcm = header.index("rcm_error_m")
    measured = header.index("rcm_measured_m") if "rcm_measured_m" in header else None
    counts, events = {}, {}
    static, per_period = {}, {}
    states = commands = periods = 0
    factory = DecoderFactory()
    decoders = {}
    with open(mcap_path, "rb") as f:
        read = killed_messages(f, ended) if killed else make_reader(f).iter_messages()
        for schema, channel, message in read:
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert channel.message_encoding == "cdr", channel.topic
            if schema.id not in decoders:
                decoders[schema.id] = factory.decoder_for(channel.message_encoding, schema)
            msg = decoders[schema.id](message.data)
            if channel.topic == "/pivot/period" and periods >= len(rows):
                periods += 1  # past the log's last row (its buffer died with a killed run)
            elif channel.topic == "/pivot/period":
                row = rows[periods]
                # The log's text is the shortest round-trip form: equal doubles, to the last digit.
                assert msg.rcm_error_m == float(row[rcm]), (periods, msg.rcm_error_m, row[rcm])
                if measured is not None:
                    assert msg.rcm_measured_m == float(row[measured]), periods
                periods += 1
            elif channel.topic == "/pivot/events":
                name = f"{msg.event}:{msg.phase}"
                events[name] = events.get(name, 0) + 1
            elif channel.topic == "/tf_static":
                static.update({t.child_frame_id: t.header.frame_id for t in msg.transforms})
            elif channel.topic == "/tf":
                links = {t.child_frame_id: t.header.frame_id for t in msg.transforms}
                assert connected(static, links), f"/tf not connected at {message.log_time} ns"
            elif channel.topic in ("/joint_states", "/joint_commands"):
                k = states if channel.topic == "/joint_states" else commands
                if k >= len(rows):
                    states, commands = (states + 1, commands) if channel.topic == "/joint_states" else (states, commands + 1)
                    continue
                row = rows[k]
                qi, dqi = (q_meas, dq_meas) if channel.topic == "/joint_states" else (q_cmd, dq_cmd)
                want_q = [float(row[i]) for i in qi]
                want_dq = [float(row[i]) for i in dqi]
                assert list(msg.position) == want_q, (channel.topic, k, list(msg.position), want_q)
                assert list(msg.velocity) == want_dq, (channel.topic, k)
                assert message.log_time == round(float(row[0]) * 1e9), (k, message.log_time, row[0])
                if "--wall-clock" in sys.argv:
                    now = time.time_ns()
                    assert now - 3600e9 < message.publish_time <= now, (k, message.publish_time)
                else:
                    assert message.publish_time == message.log_time, k
                if channel.topic == "/joint_states":
                    states += 1
                else:
                    commands += 1
    if killed:
        compared = min(states, commands, periods, len(rows))
        assert ended and compared > 0, (ended, states, len(rows))
        print(json.dumps({"periods": min(states, commands, periods), "compared": compared,
                          "ended": ended[:1], "topics": counts}))
        return
    assert states == commands == periods, (states, commands, periods)
    if cut:
        assert 0 < states <= len(rows), (states, len(rows))
    else:
        assert states == len(rows), (states, len(rows))
        assert counts.get("/pivot/summary") == 1, counts
    assert counts.get("/robot_description") == 1 and counts.get("/tf_static") == 1
    if "--same-as" in sys.argv:
        other = sys.argv[sys.argv.index("--same-as") + 1]
        assert messages_by_topic(mcap_path) == messages_by_topic(other), "differs from " + other
    print(json.dumps({"periods": states, "topics": counts, "events": events}))


def messages_by_topic(path, skip=("/tf", "/pivot/trocar/wrench")):
    out = {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.topic not in skip:
                out.setdefault(channel.topic, []).append((message.log_time, bytes(message.data)))
    return out


if __name__ == "__main__":
    main()
