"""Every shipped scenario against the JSON Schema `flexlink schema` writes, with a validator
flexlink did not write (jsonschema, draft 2020-12), and two broken copies that must fail it: one
with an unknown key, one with a wrong type.

    python validate_scenarios.py SCHEMA.json scenarios/*.toml
"""

import copy
import json
import sys
import tomllib

import jsonschema


def main() -> int:
    schema = json.load(open(sys.argv[1]))
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    files = sys.argv[2:]
    assert files, "no scenarios given"
    for path in files:
        with open(path, "rb") as f:
            scenario = tomllib.load(f)
        errors = [f"{'.'.join(map(str, e.absolute_path))}: {e.message}" for e in validator.iter_errors(scenario)]
        if errors:
            print(f"{path}: does not validate:\n  " + "\n  ".join(errors))
            return 1
        # An unknown key (a typo of a real one) and a wrong type must each fail.
        typo = copy.deepcopy(scenario)
        typo["controller"]["kpp"] = 1.0
        wrong = copy.deepcopy(scenario)
        wrong["duration_secs"] = "ten"
        for name, bad in [("an unknown key controller.kpp", typo), ("duration_secs a string", wrong)]:
            if validator.is_valid(bad):
                print(f"{path} with {name}: validates, but must not")
                return 1
    print(f"{len(files)} scenarios validate against {sys.argv[1]}; an unknown key and a wrong type fail it")
    return 0


if __name__ == "__main__":
    sys.exit(main())
