#!/usr/bin/env python3
"""Check a kairos run log (MCAP) with the reference Python reader.

    python3 tests/python/check_log.py LOG.mcap [--expect-topic T ...] [--stream]

Validates every JSON message against its channel's schema record (JSON Schema draft
2020-12, Foxglove's official schemas included), requires the `run` metadata record, reads the
attachments, and prints a JSON report on stdout:

    {"file": ..., "mode": "indexed"|"stream", "messages": N, "channels": {topic: count},
     "schemas": {topic: schema name}, "metadata": {name: {key: value}},
     "attachments": [names], "truncated": null | "reader error at the end"}

Exit status: 0 when everything checks, 1 on the first failure (reported on stderr with the
topic and the message's index on its topic, from 0), 2 on bad usage.

Default mode opens the file through its index (`mcap.reader.make_reader`): the file must be
finished (a summary), and the per-channel counts must match its statistics. `--stream` reads
linearly (`NonSeekingReader`, `log_time_order=False`), for recovered or `.partial` files: a
truncated tail ends the read and is reported as "truncated" (exit 0 unless --strict).

Needs `pip install mcap jsonschema`.
"""

import argparse
import json
import sys

try:
    from jsonschema import Draft202012Validator
    from jsonschema.exceptions import best_match
    from mcap.reader import NonSeekingReader, make_reader
except ImportError as e:  # pragma: no cover - environment problem
    print(f"check_log: missing dependency ({e}): pip install mcap jsonschema", file=sys.stderr)
    sys.exit(2)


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
        self.skipped = {}  # topic -> non-JSON messages (not validated)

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
        where = f"{topic} message {index} (log time {message.log_time} ns)"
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
        "schemas": dict(sorted(checker.schema_names.items())),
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
