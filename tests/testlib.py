"""Helpers of the Python test scripts (tests/ble/*.py, tests/schema/*.py): the ok/FAIL
checks with their count and exit status, the scratch folder, the schema validator of
tests/schema/validate.py, and an interpreter with given modules.

    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    import testlib
    checks = testlib.Checks()
    report = checks.report
    ...
    checks.finish()  # prints "N passed, M failed", exits 1 when a check failed
"""
import os
import shutil
import subprocess
import sys

TESTS_DIR = os.path.dirname(os.path.abspath(__file__))
VALIDATE = os.path.join(TESTS_DIR, "schema", "validate.py")


class Checks:
    """Counts the checks of a test script and prints each: "ok   name", or "FAIL name"
    followed by `detail_lines` lines of its detail ("     | ..."; negative: the last ones,
    positive: the first ones)."""

    def __init__(self, detail_lines=-30):
        self.passed = 0
        self.failed = 0
        self.detail_lines = detail_lines

    def report(self, ok, name, detail=""):
        """Records one check; returns whether it passed."""
        if ok:
            self.passed += 1
            print("ok   " + name, flush=True)
        else:
            self.failed += 1
            print("FAIL " + name, flush=True)
            lines = str(detail).splitlines()
            n = self.detail_lines
            for line in lines[n:] if n < 0 else lines[:n]:
                print("     | " + line, flush=True)
        return bool(ok)

    def finish(self, extra_failures=0):
        """Prints the count and exits: 0 when every check passed, 1 otherwise."""
        failed = self.failed + extra_failures
        print(f"{self.passed} passed, {failed} failed", flush=True)
        sys.exit(1 if failed else 0)


def fresh_workdir(path):
    """Empties (or creates) the scratch folder `path`, makes it the current directory and
    returns its absolute path."""
    path = os.path.abspath(path)
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    os.chdir(path)
    return path


def validate_output(path, *args):
    """Runs tests/schema/validate.py output PATH ARGS (e.g. --command serial --error,
    --schema ble-calibrate); returns (whether it validates, its messages)."""
    v = subprocess.run([sys.executable, VALIDATE, "output", path, *args], capture_output=True,
                       text=True)
    return v.returncode == 0, v.stdout + v.stderr


def python_with(*modules):
    """An interpreter that imports every module given (this one, else Debian's
    /usr/bin/python3), or None."""
    code = "import " + ", ".join(modules)
    for py in (sys.executable, "/usr/bin/python3"):
        if py and os.path.exists(py) and subprocess.run([py, "-c", code],
                                                        capture_output=True).returncode == 0:
            return py
    return None
