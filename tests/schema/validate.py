#!/usr/bin/env python3
"""Validates imucal's JSON against the schemas of cmake/schema (python3-jsonschema).

  validate.py [--schemas DIR] output FILE [--command NAME] [--error | --no-error]
      FILE is one --json output of `imucal` or `imucal-ble`: one JSON object, or one
      object per line (session, monitor). Each object must carry "command" (NAME when
      given) and "version" and validate against DIR/<command>.schema.json, or, when it
      has "error", against DIR/error.schema.json. --error: the output must end with an
      error object; --no-error: it must hold none. --schema NAME: DIR/NAME.schema.json
      instead of the command's (imucal-ble calibrate: ble-calibrate, not imucal's calibrate).
  validate.py [--schemas DIR] calibration FILE...   calibration files (calibration-file.schema.json)
  validate.py [--schemas DIR] placement FILE...     placement models (placement-model.schema.json)
  validate.py [--schemas DIR] check                 every schema is a valid draft 2020-12 schema
  validate.py [--schemas DIR] scan DIR --imucal BIN
      every file under DIR that is a --json output (JSON objects with "command") is
      validated as one; every imucal-calibration file that `BIN export --format json`
      reads is validated as a calibration file (what the reader accepts, the schema must)

Exit status 0 when everything validates, 1 otherwise (each problem on stderr: file,
line of a JSON-lines output, the JSON path and the schema's complaint).
"""
import argparse
import json
import os
import stat
import sys

try:
    import jsonschema
except ImportError:  # an interpreter without it (a pyenv python): Debian's, which install-deps fills
    if sys.executable != "/usr/bin/python3" and os.path.exists("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    sys.exit("validate.py: no python3 module jsonschema (install python3-jsonschema)")

HERE = os.path.dirname(os.path.abspath(__file__))
# imucal-ble's serial and stream print the same summary
SCHEMA_OF_COMMAND = {"serial": "ble-summary", "stream": "ble-summary"}
DEFAULT_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "cmake", "schema"))


class Schemas:
    def __init__(self, directory):
        self.directory = directory
        self.by_name = {}
        for name in sorted(os.listdir(directory)):
            if name.endswith(".schema.json"):
                with open(os.path.join(directory, name), encoding="utf-8") as f:
                    self.by_name[name[: -len(".schema.json")]] = json.load(f)
        self.validators = {}

    def validator(self, name):
        if name not in self.by_name:
            return None
        if name not in self.validators:
            schema = self.by_name[name]
            cls = jsonschema.validators.validator_for(schema)
            try:  # jsonschema >= 4.18: the referencing library
                from referencing import Registry, Resource

                registry = Registry().with_resources(
                    (s["$id"], Resource.from_contents(s)) for s in self.by_name.values())
                self.validators[name] = cls(schema, registry=registry)
            except ImportError:  # Debian 12's jsonschema 4.10: RefResolver
                store = {s["$id"]: s for s in self.by_name.values()}
                resolver = jsonschema.RefResolver.from_schema(schema, store=store)
                self.validators[name] = cls(schema, resolver=resolver)
        return self.validators[name]

    def problems(self, name, doc):
        v = self.validator(name)
        if v is None:
            return [f"no schema {name}.schema.json in {self.directory}"]
        out = []
        for e in sorted(v.iter_errors(doc), key=lambda e: list(e.absolute_path)):
            where = "/".join(str(p) for p in e.absolute_path) or "(top level)"
            out.append(f"at {where}: {e.message[:300]}")
        return out


def load_documents(path):
    """One JSON document, or JSON lines: [(line or None, object)]."""
    with open(path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    if not text.strip():
        raise ValueError("empty: a --json run prints a JSON object")
    try:
        return [(None, json.loads(text))]
    except RecursionError:
        raise ValueError("nested too deeply to be read")
    except json.JSONDecodeError:
        pass
    docs = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            docs.append((n, json.loads(line)))
        except json.JSONDecodeError as e:
            raise ValueError(f"line {n} is not JSON ({e.msg}, column {e.colno})")
        except RecursionError:
            raise ValueError(f"line {n} is nested too deeply to be read")
    return docs


def check_output(schemas, path, command=None, error=None, schema_name=None):
    try:
        docs = load_documents(path)
    except (OSError, ValueError) as e:
        return [f"{path}: {e}"]
    problems = []
    for line, doc in docs:
        at = f"{path}" + (f":{line}" if line else "")
        if not isinstance(doc, dict):
            problems.append(f"{at}: expected a JSON object, found {type(doc).__name__}")
            continue
        name = doc.get("command")
        if not isinstance(name, str):
            problems.append(f"{at}: missing \"command\" (every --json object names its command)")
            continue
        if command is not None and name != command:
            problems.append(f"{at}: \"command\" is {name!r}, expected {command!r}")
        schema = "error" if "error" in doc else schema_name or SCHEMA_OF_COMMAND.get(name, name)
        problems += [f"{at}: {schema}.schema.json: {p}" for p in schemas.problems(schema, doc)]
    errors = [d for _, d in docs if isinstance(d, dict) and "error" in d]
    if error is True and not (docs and isinstance(docs[-1][1], dict) and "error" in docs[-1][1]):
        problems.append(f"{path}: the command failed but its output does not end with an "
                        "\"error\" object")
    if error is False and errors:
        problems.append(f"{path}: the command succeeded but its output holds an \"error\" object")
    if error is True and len(errors) > 1:
        problems.append(f"{path}: {len(errors)} error objects, expected one")
    return problems


def check_files(schemas, schema, paths):
    problems = []
    for path in paths:
        try:
            with open(path, encoding="utf-8") as f:
                doc = json.load(f)
        except (OSError, ValueError) as e:
            problems.append(f"{path}: {e}")
            continue
        problems += [f"{path}: {schema}.schema.json: {p}" for p in schemas.problems(schema, doc)]
    return problems


def scan(schemas, directory, imucal):
    import subprocess

    problems, outputs, calibrations = [], 0, 0
    for root, _, files in os.walk(directory):
        for name in sorted(files):
            path = os.path.join(root, name)
            try:
                st = os.lstat(path)  # FIFOs, devices and links are left alone
                if not stat.S_ISREG(st.st_mode) or st.st_size > 20_000_000:
                    continue
                with open(path, "rb") as f:
                    head = f.read(1)
                if head != b"{":
                    continue
                docs = load_documents(path)
            except (OSError, ValueError):
                continue  # not JSON: a planted bad file, a CSV, a text report
            first = docs[0][1]
            if not isinstance(first, dict):
                continue
            if "command" in first and "version" in first:
                outputs += 1
                problems += check_output(schemas, path)
            elif first.get("format") == "imucal-calibration" and len(docs) == 1:
                r = subprocess.run([imucal, "export", "--format", "json", "--calibration", path],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                if r.returncode == 0:
                    calibrations += 1
                    problems += check_files(schemas, "calibration-file", [path])
    print(f"schema scan of {directory}: {outputs} --json outputs, {calibrations} calibration "
          f"files validated, {len(problems)} problems")
    return problems


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--schemas", default=DEFAULT_DIR)
    sub = ap.add_subparsers(dest="what", required=True)
    o = sub.add_parser("output")
    o.add_argument("file")
    o.add_argument("--command")
    o.add_argument("--schema")
    g = o.add_mutually_exclusive_group()
    g.add_argument("--error", dest="error", action="store_const", const=True)
    g.add_argument("--no-error", dest="error", action="store_const", const=False)
    for name in ("calibration", "placement"):  # calibration-file, placement-model.schema.json
        p = sub.add_parser(name)
        p.add_argument("files", nargs="+")
    sub.add_parser("check")
    sc = sub.add_parser("scan")
    sc.add_argument("directory")
    sc.add_argument("--imucal", required=True)
    a = ap.parse_args(argv)
    schemas = Schemas(a.schemas)
    if a.what == "output":
        problems = check_output(schemas, a.file, a.command, a.error, a.schema)
    elif a.what == "check":
        problems = []
        for name, s in schemas.by_name.items():
            try:
                jsonschema.validators.validator_for(s).check_schema(s)
            except jsonschema.exceptions.SchemaError as e:
                problems.append(f"{name}.schema.json: {e.message}")
            if not s.get("$id", "").endswith("/" + name + ".schema.json"):
                problems.append(f"{name}.schema.json: \"$id\" must end with /{name}.schema.json")
    elif a.what == "scan":
        problems = scan(schemas, a.directory, a.imucal)
    else:
        schema = "calibration-file" if a.what == "calibration" else "placement-model"
        problems = check_files(schemas, schema, a.files)
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
