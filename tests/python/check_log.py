#!/usr/bin/env python3
"""Check a kairos run log (MCAP) with the reference Python reader.

    python3 tests/python/check_log.py LOG.mcap [--expect-topic T ...] [--stream]

Validates every JSON message against its channel's schema record (JSON Schema draft
2020-12, Foxglove's official schemas included); decodes every CDR message (`cdr` + `ros2msg`:
the per-arm state, command and TBG topics) with `mcap-ros2-support`, checks the kairos
records' fields (exactly the schema's fields, finite numbers, NaN only for an absent goal or
error, len(q) == len(qd), one joint count per arm across state and command, task >= -1) and
re-encodes each with `mcap-ros2-support`'s serializer, which must give back the stored bytes
(so layout, alignment and padding are what ROS 2 tools expect); requires the `run` metadata
record, reads the attachments, and prints a JSON report on stdout:

    {"file": ..., "mode": "indexed"|"stream", "messages": N, "channels": {topic: count},
     "encodings": {topic: "json"|"cdr"}, "schemas": {topic: schema name},
     "validated_json": N, "decoded_cdr": N, "reencoded_cdr": N,
     "metadata": {name: {key: value}}, "attachments": [names],
     "truncated": null | "reader error at the end"}

Exit status: 0 when everything checks, 1 on the first failure (reported on stderr with the
topic and the message's index on its topic, from 0), 2 on bad usage.

Default mode opens the file through its index (`mcap.reader.make_reader`): the file must be
finished (a summary), and the per-channel counts must match its statistics. `--stream` reads
linearly (`NonSeekingReader`, `log_time_order=False`), for recovered or `.partial` files: a
truncated tail ends the read and is reported as "truncated" (exit 0 unless --strict).

Messages are decoded one by one through `mcap_ros2.decoder.DecoderFactory().decoder_for(...)`
rather than `iter_decoded_messages`, so that a message that does not decode is reported with
its topic and index (and, with --stream, is not mistaken for a truncated tail).

Needs `pip install mcap mcap-ros2-support jsonschema`.
"""

import argparse
import json
import math
import sys

try:
    from jsonschema import Draft202012Validator
    from jsonschema.exceptions import best_match
    from mcap.reader import NonSeekingReader, make_reader
    from mcap_ros2.decoder import DecoderFactory
except ImportError as e:  # pragma: no cover - environment problem
    print(
        f"check_log: missing dependency ({e}): pip install mcap mcap-ros2-support jsonschema",
        file=sys.stderr,
    )
    sys.exit(2)

try:  # the serializer behind mcap_ros2.writer; private module, so optional
    from mcap_ros2._dynamic import serialize_dynamic
except ImportError:  # pragma: no cover - other mcap-ros2-support versions
    serialize_dynamic = None

# Fields of the kairos CDR records, in schema order (see crates/kairos-log/src/schemas.rs).
KAIROS_CDR_FIELDS = {
    "kairos/msg/ArmState": ["t", "tick", "q", "qd", "x", "xd", "goal", "error"],
    "kairos/msg/ArmCommand": ["t", "tick", "tau"],
    "kairos/msg/TbgState": [
        "t", "tick", "task", "xi", "s", "a", "zeta", "q_subtask", "phase"
    ],
}


class Failure(Exception):
    """A check that failed; the message says what and where."""


def reject_constant(name):
    # JSON has no NaN or Infinity; Python's json module would accept them.
    raise ValueError(f"non-JSON number {name}")


class Checker:
    def __init__(self, path):
        self.path = path
        self.validators = {}  # schema id -> validator
        self.counts = {}  # topic -> messages
        self.schema_names = {}  # topic -> schema name
        self.encodings = {}  # topic -> message encoding
        self.skipped = {}  # topic -> messages of other encodings (not checked)
        self.cdr_factory = DecoderFactory()
        self.cdr_decoders = {}  # schema id -> decode function
        self.cdr_encoders = {}  # schema id -> encode function
        self.validated_json = 0
        self.decoded_cdr = 0
        self.reencoded_cdr = 0
        self.joints = {}  # arm -> (joint count, where it was first seen)

    def validator(self, schema):
        v = self.validators.get(schema.id)
        if v is None:
            if schema.encoding != "jsonschema":
                raise Failure(
                    f"schema {schema.name!r} (id {schema.id}) has encoding "
                    f"{schema.encoding!r}, not 'jsonschema'"
                )
            try:
                doc = json.loads(schema.data)
                Draft202012Validator.check_schema(doc)
            except Exception as e:
                raise Failure(f"schema {schema.name!r} is not a valid JSON Schema: {e}")
            v = Draft202012Validator(doc)
            self.validators[schema.id] = v
        return v

    def message(self, schema, channel, message):
        topic = channel.topic
        index = self.counts.get(topic, 0)
        self.counts[topic] = index + 1
        self.encodings[topic] = channel.message_encoding
        where = f"{topic} message {index} (log time {message.log_time} ns)"
        if channel.message_encoding == "cdr":
            self.cdr_message(schema, channel, message, where)
            return
        if channel.message_encoding != "json":
            self.skipped[topic] = self.skipped.get(topic, 0) + 1
            return
        if schema is None:
            raise Failure(f"{where}: JSON channel without a schema")
        self.schema_names[topic] = schema.name
        try:
            doc = json.loads(message.data, parse_constant=reject_constant)
        except ValueError as e:
            raise Failure(f"{where}: not valid JSON: {e}")
        err = best_match(self.validator(schema).iter_errors(doc))
        if err is not None:
            at = "/".join(str(p) for p in err.absolute_path) or "(root)"
            raise Failure(
                f"{where}: violates schema {schema.name!r} at {at}: {err.message}"
            )
        self.validated_json += 1

    def cdr_codec(self, schema):
        decoder = self.cdr_decoders.get(schema.id)
        if decoder is None:
            try:
                decoder = self.cdr_factory.decoder_for("cdr", schema)
            except Exception as e:
                raise Failure(
                    f"schema {schema.name!r} ({schema.encoding}) does not parse: "
                    f"{type(e).__name__}: {e}"
                )
            if decoder is None:
                raise Failure(
                    f"schema {schema.name!r} has encoding {schema.encoding!r}: "
                    "mcap-ros2-support decodes CDR with 'ros2msg' schemas only"
                )
            self.cdr_decoders[schema.id] = decoder
            if serialize_dynamic is not None:
                encoders = serialize_dynamic(schema.name, schema.data.decode())
                self.cdr_encoders[schema.id] = encoders[schema.name]
        return decoder, self.cdr_encoders.get(schema.id)

    def cdr_message(self, schema, channel, message, where):
        if schema is None:
            raise Failure(f"{where}: CDR channel without a schema")
        self.schema_names[channel.topic] = schema.name
        decode, encode = self.cdr_codec(schema)
        try:
            msg = decode(message.data)
        except Exception as e:
            raise Failure(f"{where}: does not decode as {schema.name!r}: {type(e).__name__}: {e}")
        self.decoded_cdr += 1
        fields = KAIROS_CDR_FIELDS.get(schema.name)
        if fields is not None:
            try:
                check_kairos_record(schema.name, fields, msg)
            except ValueError as e:
                raise Failure(f"{where}: {schema.name}: {e}")
            if schema.name != "kairos/msg/TbgState":
                joints = len(msg.q) if schema.name == "kairos/msg/ArmState" else len(msg.tau)
                arm = channel.metadata.get("arm", channel.topic)
                seen = self.joints.setdefault(arm, (joints, where))
                if seen[0] != joints:
                    raise Failure(
                        f"{where}: {joints} joints, but {seen[1]} had {seen[0]} (arm {arm!r})"
                    )
        if encode is not None:
            try:
                again = encode(msg)
            except Exception as e:
                raise Failure(f"{where}: re-encoding failed: {type(e).__name__}: {e}")
            if again != message.data:
                raise Failure(
                    f"{where}: re-encoding with mcap-ros2-support gives different bytes "
                    f"({len(again)} vs {len(message.data)} stored): layout or padding differs"
                )
            self.reencoded_cdr += 1


def check_kairos_record(name, fields, msg):
    """Raises ValueError naming the first field that breaks the kairos conventions."""
    have = list(getattr(msg, "__slots__", vars(msg)))
    if have != fields:
        raise ValueError(f"fields {have}, expected {fields}")

    def finite(field, v):
        if not math.isfinite(v):
            raise ValueError(f"{field} = {v}: must be finite")

    finite("t", msg.t)
    if msg.t < 0:
        raise ValueError(f"t = {msg.t}: must be >= 0")
    if name == "kairos/msg/ArmState":
        if len(msg.q) != len(msg.qd):
            raise ValueError(f"len(q) = {len(msg.q)} but len(qd) = {len(msg.qd)}")
        for field in ("q", "qd", "x", "xd"):
            for i, v in enumerate(getattr(msg, field)):
                finite(f"{field}[{i}]", v)
        for field in ("x", "xd", "goal"):
            if len(getattr(msg, field)) != 2:
                raise ValueError(f"{field} has {len(getattr(msg, field))} entries, not 2")
        absent = [math.isnan(v) for v in msg.goal]
        if absent[0] != absent[1]:
            raise ValueError(f"goal = {list(msg.goal)}: NaN (absent) in one coordinate only")
        for i, v in enumerate(msg.goal):
            if not math.isnan(v):
                finite(f"goal[{i}]", v)
        if not math.isnan(msg.error):
            finite("error", msg.error)
            if msg.error < 0:
                raise ValueError(f"error = {msg.error}: must be >= 0 (or NaN: no goal)")
    elif name == "kairos/msg/ArmCommand":
        for i, v in enumerate(msg.tau):
            finite(f"tau[{i}]", v)
    else:
        if msg.task < -1:
            raise ValueError(f"task = {msg.task}: must be -1 (idle) or >= 0")
        for field in ("xi", "s", "a", "zeta", "q_subtask"):
            finite(field, getattr(msg, field))
        if not isinstance(msg.phase, str):
            raise ValueError(f"phase = {msg.phase!r}: not a string")


def check_indexed(path, checker):
    with open(path, "rb") as f:
        reader = make_reader(f)
        try:
            summary = reader.get_summary()
        except Exception as e:
            raise Failure(
                f"cannot read the summary ({type(e).__name__}: {e}): not finished "
                "(crashed run?); recover it, or use --stream"
            )
        if summary is None:
            raise Failure("no summary section (not finished?): recover it, or use --stream")
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            checker.message(schema, channel, message)
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = [a.name for a in reader.iter_attachments()]
        stats = summary.statistics
        if stats is not None:
            for cid, n in stats.channel_message_counts.items():
                topic = summary.channels[cid].topic
                if checker.counts.get(topic, 0) != n:
                    raise Failure(
                        f"{topic}: read {checker.counts.get(topic, 0)} messages, "
                        f"statistics say {n}"
                    )
        topics = {c.topic for c in summary.channels.values()}
    return metadata, attachments, topics, None


def check_stream(path, checker):
    truncated = None
    topics = set()

    def stream(pass_name, it):
        # A recovered file ends cleanly; a .partial one ends in an exception after its last
        # complete record.
        nonlocal truncated
        try:
            yield from it
        except Exception as e:
            if truncated is None:
                truncated = f"{pass_name}: {type(e).__name__}: {e}"

    with open(path, "rb") as f:
        reader = NonSeekingReader(f)
        for schema, channel, message in stream(
            "messages", reader.iter_messages(log_time_order=False)
        ):
            topics.add(channel.topic)
            checker.message(schema, channel, message)
    with open(path, "rb") as f:
        metadata = {
            m.name: dict(m.metadata)
            for m in stream("metadata", NonSeekingReader(f).iter_metadata())
        }
    with open(path, "rb") as f:
        attachments = [
            a.name for a in stream("attachments", NonSeekingReader(f).iter_attachments())
        ]
    return metadata, attachments, topics, truncated


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("log", help="the MCAP file")
    ap.add_argument(
        "--expect-topic",
        action="append",
        default=[],
        metavar="T",
        help="fail unless topic T exists and has at least one message (repeatable)",
    )
    ap.add_argument(
        "--stream",
        action="store_true",
        help="read linearly (NonSeekingReader, file order): recovered or partial files",
    )
    ap.add_argument(
        "--strict",
        action="store_true",
        help="with --stream: also fail when the file ends in a truncated record",
    )
    args = ap.parse_args()

    checker = Checker(args.log)
    try:
        try:
            open(args.log, "rb").close()
        except OSError as e:
            raise Failure(f"cannot open: {e.strerror}")
        if args.stream:
            metadata, attachments, topics, truncated = check_stream(args.log, checker)
        else:
            metadata, attachments, topics, truncated = check_indexed(args.log, checker)
        if truncated is not None and args.strict:
            raise Failure(f"truncated: {truncated}")
        if "run" not in metadata:
            raise Failure("no `run` metadata record")
        for t in args.expect_topic:
            if t not in topics:
                raise Failure(f"expected topic {t} is missing (topics: {sorted(topics)})")
            if checker.counts.get(t, 0) == 0:
                raise Failure(f"expected topic {t} has no messages")
    except Failure as e:
        print(f"check_log: FAIL: {args.log}: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # a reader error: still a failure with the file named
        print(f"check_log: FAIL: {args.log}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1

    report = {
        "file": args.log,
        "mode": "stream" if args.stream else "indexed",
        "messages": sum(checker.counts.values()),
        "channels": dict(sorted(checker.counts.items())),
        "encodings": dict(sorted(checker.encodings.items())),
        "schemas": dict(sorted(checker.schema_names.items())),
        "validated_json": checker.validated_json,
        "decoded_cdr": checker.decoded_cdr,
        "reencoded_cdr": checker.reencoded_cdr,
        "metadata": metadata,
        "attachments": attachments,
        "truncated": truncated,
    }
    if checker.skipped:
        report["not_validated"] = checker.skipped
    json.dump(report, sys.stdout, indent=2)
    print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
