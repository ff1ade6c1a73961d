"""Validates TOML scene files against pivot's scene JSON Schema with the `jsonschema`
package (an implementation of JSON Schema independent of the Rust code that wrote it).

Usage: python3 check_schema.py SCHEMA.json SCENE.toml...
The schema itself is checked against the 2020-12 meta-schema first. TOML tells integers
from floats where JSON does not, so "integer" means a TOML integer here, as it does to a
TOML editor. Prints one JSON line per scene: {"file", "valid", "errors"} (at most three
error messages, each with the path of the key it is about); a file that is not TOML is
reported as invalid with its parse error.
"""
import json
import sys
import tomllib

import jsonschema
from jsonschema import Draft202012Validator


def toml_validator(schema):
    integers = Draft202012Validator.TYPE_CHECKER.redefine(
        "integer", lambda _checker, v: isinstance(v, int) and not isinstance(v, bool)
    )
    kind = jsonschema.validators.extend(Draft202012Validator, type_checker=integers)
    return kind(schema)


def main():
    with open(sys.argv[1]) as f:
        schema = json.load(f)
    Draft202012Validator.check_schema(schema)
    validator = toml_validator(schema)
    for path in sys.argv[2:]:
        try:
            with open(path, "rb") as f:
                scene = tomllib.load(f)
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
            print(json.dumps({"file": path, "valid": False, "errors": [f"not TOML: {e}"]}))
            continue
        errors = sorted(validator.iter_errors(scene), key=lambda e: list(e.absolute_path))
        shown = [f"{'.'.join(map(str, e.absolute_path))}: {e.message[:200]}" for e in errors[:3]]
        print(json.dumps({"file": path, "valid": not errors, "errors": shown}))


if __name__ == "__main__":
    main()
