"""Validates TOML files against a JSON Schema (TOML -> JSON with tomllib, then jsonschema).

Usage: validate_toml.py SCHEMA FILE...

Prints one JSON line per file: {"file", "valid", "errors": [{"path", "validator", "message"}]}
(every error, best match first), so a test can check both that good files pass and that
each bad file fails for the expected reason. Exit 0 whatever the verdicts; 2 on bad usage.
"""

import json
import sys
import tomllib

import jsonschema
from jsonschema.validators import validator_for


def main() -> int:
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(sys.argv[1], encoding="utf-8") as f:
        schema = json.load(f)
    cls = validator_for(schema)
    cls.check_schema(schema)
    validator = cls(schema)
    for path in sys.argv[2:]:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
        errors = sorted(validator.iter_errors(doc), key=jsonschema.exceptions.relevance)
        out = {
            "file": path,
            "valid": not errors,
            "errors": [
                {
                    "path": "".join(
                        f"[{p}]" if isinstance(p, int) else f".{p}" for p in e.absolute_path
                    ).lstrip("."),
                    "validator": e.validator,
                    "message": e.message,
                }
                for e in errors
            ],
        }
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
