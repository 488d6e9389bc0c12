#!/usr/bin/env python3
"""Self-test of tests/schema/validate.py and cmake/schema: real outputs of imucal validate,
and one planted violation of each kind is caught, naming where it is.
Usage: selftest.py IMUCAL WORKDIR PLACEMENT_MODEL"""
import copy
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import testlib  # noqa: E402
import validate  # noqa: E402

imucal, work, model_path = (os.path.abspath(a) for a in sys.argv[1:4])
testlib.fresh_workdir(work)
schemas = validate.Schemas(validate.DEFAULT_DIR)
checks = testlib.Checks(detail_lines=20)
report = checks.report




def run(args, out=None):
    r = subprocess.run([imucal] + args, capture_output=True, text=True)
    if out:
        open(out, "w").write(r.stdout)
    return r


def output_problems(doc, command=None, error=None, name="doc.json"):
    with open(name, "w") as f:
        if isinstance(doc, list):
            f.write("".join(json.dumps(d) + "\n" for d in doc))
        else:
            json.dump(doc, f)
    return validate.check_output(schemas, name, command, error)


def file_problems(schema, doc, name="file.json"):
    with open(name, "w") as f:
        json.dump(doc, f)
    return validate.check_files(schemas, schema, [name])


def caught(name, problems, where):
    report(bool(problems) and any(where in p for p in problems),
           f"planted: {name} is caught ({where})", "\n".join(problems) or "no problem found")


run(["simulate", "--procedure", "six-position", "-o", "six.csv"])
run(["simulate", "--procedure", "sequence", "--pose", "+z:6", "-o", "still.csv"])
r = run(["stats", "--input", "six.csv", "--json"], "stats.json")
stats = json.load(open("stats.json"))
report(r.returncode == 0 and not output_problems(stats, "stats", False),
       "imucal stats --json validates", output_problems(stats))
run(["check-pose", "--input", "still.csv", "--target", "+z", "--json"], "pose.json")
pose = json.load(open("pose.json"))
report(not output_problems(pose, "check-pose", False), "imucal check-pose --json validates",
       output_problems(pose))
r = run(["calibrate", "--method", "six-position", "--input", "six.csv", "--output", "cal.json",
         "--json"], "calibrate.json")
calib = json.load(open("calibrate.json"))
report(r.returncode == 0 and not output_problems(calib, "calibrate", False),
       "imucal calibrate --method six-position --json validates", output_problems(calib))
cal = json.load(open("cal.json"))
report(not file_problems("calibration-file", cal), "the calibration file it wrote validates",
       file_problems("calibration-file", cal))
run(["stats", "--input", "missing.csv", "--json"], "error.json")
err = json.load(open("error.json"))
report(not output_problems(err, "stats", True), "the --json error object validates",
       output_problems(err))
model = json.load(open(model_path))
report(not file_problems("placement-model", model), "examples/placement/lower_body.json validates",
       file_problems("placement-model", model))

# --- planted violations, one of each kind
d = copy.deepcopy(stats); del d["command"]
caught("an output without \"command\"", output_problems(d), 'missing "command"')
d = copy.deepcopy(stats); del d["version"]
caught("an output without \"version\"", output_problems(d), "'version' is a required property")
d = copy.deepcopy(stats); d["version"] = 1
caught("a number for \"version\"", output_problems(d), "at version")
d = copy.deepcopy(stats); d["samples"] = [0, 10]
caught("a range for \"samples\" (a count)", output_problems(d), "at samples")
d = copy.deepcopy(stats); d["timing"]["gaps"] = "none"
caught("a wrong type deep inside", output_problems(d), "at timing/gaps")
caught("the output of another command", output_problems(stats, command="calibrate"),
       "expected 'calibrate'")
d = copy.deepcopy(stats); d["command"] = "frobnicate"
caught("an unknown command", output_problems(d), "frobnicate")
d = copy.deepcopy(pose); d["target"] = "+z"
caught("a pose name for \"target\" (a unit vector)", output_problems(d), "at target")
d = copy.deepcopy(calib); d["matrix"] = d["matrix"][:2]
caught("a 2-row matrix in calibrate --json", output_problems(d), "at matrix")
d = copy.deepcopy(calib); del d["bias_u"]
caught("a six-position output without bias_u", output_problems(d), "'bias_u' is a required")
d = copy.deepcopy(err); d["error"]["code"] = "bogus"
caught("an unknown error code", output_problems(d), "at error/code")
d = copy.deepcopy(err); del d["error"]["message"]
caught("an error without its message", output_problems(d), "'message' is a required")
caught("a failed run without an error object", output_problems(stats, error=True),
       'does not end with an "error" object')
caught("a successful run with an error object", output_problems(err, error=False),
       'holds an "error" object')
caught("JSON lines: the bad line is named", output_problems([stats, d]), "doc.json:2")
c = copy.deepcopy(cal); c["accelerometer"]["matrix"] = c["accelerometer"]["matrix"][:2]
caught("a calibration file with a 2-row matrix", file_problems("calibration-file", c),
       "at accelerometer/matrix")
c = copy.deepcopy(cal); del c["format"]
caught("a calibration file without \"format\"", file_problems("calibration-file", c),
       "'format' is a required")
c = copy.deepcopy(cal); c["version"] = "1"
caught("a string calibration-file version", file_problems("calibration-file", c), "at version")
c = copy.deepcopy(cal); c["magnetometer"] = dict(c["accelerometer"], g_sensitivity=[[0] * 3] * 3)
caught("g_sensitivity in a magnetometer block", file_problems("calibration-file", c),
       "at magnetometer")
c = {"format": "imucal-calibration", "version": 1}
caught("a calibration file without any block", file_problems("calibration-file", c),
       "(top level)")
m = copy.deepcopy(model); del m["sensors"]["pelvis"]["up"]
caught("a placement sensor without \"up\"", file_problems("placement-model", m),
       "at sensors/pelvis")
m = copy.deepcopy(model); m["joints"]["knee_l"]["sensors"] = ["thigh_l"]
caught("a joint of one sensor", file_problems("placement-model", m), "at joints/knee_l/sensors")
m = copy.deepcopy(model); m["sensors"]["bad name"] = {"up": "+z"}
caught("a sensor name with a space", file_problems("placement-model", m), "at sensors")

checks.finish()
