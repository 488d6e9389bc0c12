#!/usr/bin/env python3
"""Checks the --help of the imucal tool and of every subcommand (issue 18, "the user's language").

Every option that takes a value and is not REQUIRED shows "[default: ...]"; every numeric option
(FLOAT, INT, UINT) states its unit in its description, or is on DIMENSIONLESS below with the
reason; every help ends with the exit codes of `imucal --help`.

Usage: help_check.py IMUCAL            check the tool (exit 1 naming every miss)
       help_check.py --self-test       check that the checker catches the misses it is for
"""
import re
import subprocess
import sys

WIDTH = 30  # CLI11's name column: a longer name puts the description on the next line

# Units a description may state: symbols (case as written) and words (any case), whole words.
SYMBOLS = [r"s", r"ms", r"us", r"ns", r"Hz", r"deg", r"deg/s", r"dps", r"rad/s", r"rads", r"g",
           r"mg", r"m/s\^2", r"mps2", r"ppm", r"%", r"uT", r"T", r"gauss"]
WORDS = [r"seconds?", r"degrees?", r"samples?", r"counts?", r"raw (\w+ )?units?(\^2)?", r"lines?",
         r"rows?", r"sigma"]
UNIT_RE = re.compile(r"(?<![\w/^'])(" + "|".join(SYMBOLS) + r"|(?i:" + "|".join(WORDS) +
                     r"))(?![\w/^'])")

# Numeric options without a physical unit, with the reason (COMMAND --option, or * for any).
DIMENSIONLESS = {
    "* --seed": "a random seed",
    "* --poses": "a number of poses",
    "monitor --speed": "a ratio to real time",
}

# Misses in files other sessions own this session (examples/cli/cmd_apply.cpp, cmd_demo.cpp),
# reported instead of failing; once fixed there, the check fails until the entry is removed.
KNOWN_GAPS = {
}


def entries(text):
    """The option entries of one help text: (names, header, description)."""
    lines = text.splitlines()
    out = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if not re.match(r"^  -", line):
            i += 1
            continue
        cont = []
        j = i + 1
        while j < len(lines) and lines[j].startswith(" " * WIDTH) and lines[j].strip():
            cont.append(lines[j].strip())
            j += 1
        if cont:  # the header filled the name column: the description is below it
            header, desc = line.strip(), " ".join(cont)
        else:
            header, desc = line[:WIDTH].strip(), line[WIDTH:].strip()
        names = header.split(" ")[0]
        out.append((names, header, desc))
        i = j
    return out


def option_type(header):
    parts = header.split(" ")
    if len(parts) < 2 or not re.match(r"^[A-Z][A-Z0-9_]*(:|$)", parts[1]):
        return ""  # a flag
    return parts[1].split(":")[0]


def long_name(names):
    for n in names.split(","):
        if n.startswith("--"):
            return n
    return names


def check_help(command, text, footer, problems):
    """Appends to `problems` what the help of `command` lacks."""
    if footer and not text.rstrip().endswith(footer.rstrip()):
        problems.append(f"{command} --help: does not end with the exit codes")
    if "Exit codes:" not in text:
        problems.append(f"{command} --help: no exit codes")
    seen = 0
    for names, header, desc in entries(text):
        seen += 1
        typ = option_type(header)
        if not typ:
            continue
        name = long_name(names)
        if "REQUIRED" not in header.split(" ") and "[default: " not in desc:
            problems.append(f"{command} {name}: takes a value but shows no [default: ...]")
        if typ in ("FLOAT", "INT", "UINT"):
            plain = re.sub(r"\[default: [^\]]*\]", "", desc)
            if (f"{command} {name}" not in DIMENSIONLESS and f"* {name}" not in DIMENSIONLESS
                    and not UNIT_RE.search(plain)):
                problems.append(f"{command} {name}: a number ({typ}) whose description states "
                                f"no unit: '{desc}'")
    if seen == 0:
        problems.append(f"{command} --help: no options found (the layout changed?)")
    return seen


def footer_of(text):
    at = text.find("Exit codes:")
    return text[at:] if at >= 0 else ""


def run(imucal, *args):
    p = subprocess.run([imucal, *args], capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(args)}: exit {p.returncode}: {p.stderr}")
    return p.stdout


def check_tool(imucal):
    top = run(imucal, "--help")
    footer = footer_of(top)
    problems = []
    if not re.search(r"^  0  success$", footer, re.M) or not re.search(r"^  2  usage", footer, re.M):
        problems.append("imucal --help: the exit codes (0 success ... 2 usage) are missing")
    check_help("imucal", top, footer, problems)
    subs = re.findall(r"^  ([a-z][a-z-]*)  ", top[top.find("Subcommands:"):], re.M)
    if len(subs) < 10:
        problems.append(f"imucal --help: only {len(subs)} subcommands found: {subs}")
    options = 0
    for sub in subs:
        options += check_help(sub, run(imucal, sub, "--help"), footer, problems)
    failures = []
    for key, fix in KNOWN_GAPS.items():
        hit = [p for p in problems if p.startswith(key + ":")]
        if hit:
            print(f"known gap (another session's file, {fix}): {hit[0]}")
            problems.remove(hit[0])
        else:
            failures.append(f"{key}: fixed; remove it from KNOWN_GAPS in help_check.py")
    failures += problems
    for p in failures:
        print("FAIL", p)
    print(f"{len(subs)} subcommands, {options} options checked, {len(failures)} problems")
    return 1 if failures else 0


SAMPLE = """Do something
Usage: imucal thing [OPTIONS]

Options:
  -h,--help                   Print this help message and exit
  -i,--input FILE REQUIRED    Recording
  --window-s FLOAT:a finite number > 0
                              Still window, seconds [default: 0.5]
  --count UINT                Samples per block [default: 10]
  --mode TEXT:{a,b}           The mode [default: a]
  --json                      Machine-readable output

Exit codes:
  0  success
  2  usage
"""


def self_test():
    footer = footer_of(SAMPLE)
    failures = 0

    def expect(what, text, n, needle):
        nonlocal failures
        problems = []
        check_help("thing", text, footer, problems)
        good = len(problems) == n and all(needle in p for p in problems)
        print(("ok  " if good else "FAIL") + " self-test: " + what, problems if not good else "")
        failures += 0 if good else 1

    expect("the sample passes", SAMPLE, 0, "")
    expect("a new option without a default is caught",
           SAMPLE.replace("  --json  ", "  --new TEXT                  Something new\n  --json  "),
           1, "--new: takes a value but shows no [default")
    expect("a number without a unit is caught",
           SAMPLE.replace("Samples per block", "Block size"), 1, "--count: a number (UINT)")
    expect("a possessive 's is no unit (seconds)",
           SAMPLE.replace("Samples per block", "The recording's block size"), 1,
           "--count: a number (UINT)")
    expect("a long name with the description below, no default, is caught",
           SAMPLE.replace("[default: 0.5]", ""), 1, "--window-s: takes a value")
    expect("a help without the exit codes is caught", SAMPLE[:SAMPLE.find("Exit codes:")], 2,
           "exit codes")
    expect("a REQUIRED option needs no default", SAMPLE, 0, "")
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) == 2 and sys.argv[1] == "--self-test":
        sys.exit(self_test())
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(check_tool(sys.argv[1]))
