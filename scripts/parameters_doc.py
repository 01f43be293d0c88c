#!/usr/bin/python3
"""Writes doc/parameters.md from the code: every node parameter from
config/cmhanet.yaml (its value there, the default the launch files load, and its
comment) with the type and the range the node enforces (the registration
parameter table, `cmhanet_register --parameters`, for the registrar's; the
checks in src/ros/node_options.cpp for the node's own), and every command-line
tool's --help.

    scripts/parameters_doc.py [--check]   # --check: exit 1 when doc/parameters.md is stale"""
import argparse
import difflib
import json
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "config", "cmhanet.yaml")
READER = os.path.join(ROOT, "src", "ros", "node_options.cpp")
OUT = os.path.join(ROOT, "doc", "parameters.md")
BIN = os.path.join(ROOT, "build", "ws", "devel", "lib", "cmhanet_ros")
TOOLS = ["cmhanet_register", "cmhanet_bench", "cmhanet_track", "cmhanet_make_pairs", "cmhanet_tracker_quality"]


def yaml_entries():
    """[(section, name, value text, comment)] in file order, and the notes of each section."""
    entries, notes, section = [], {}, "general"
    for line in open(CONFIG):
        line = line.rstrip("\n")
        heading = re.match(r"#\s*---\s*(.*?)\s*---", line)
        if heading:
            section = heading.group(1)
            continue
        if re.match(r"\s+#", line) and entries:  # a comment continued on the next line
            entries[-1][3] += " " + line.strip().lstrip("#").strip()
            continue
        if line.startswith("#"):
            if entries or section != "general":
                notes.setdefault(section, []).append(line.lstrip("#").strip())
            continue
        m = re.match(r"([\w/]+):\s*(.*?)\s*(?:#\s*(.*))?$", line)
        if m:
            value = m.group(2)
            if value.count('"') == 1 or ("#" in value and not value.startswith('"')):
                value = value.split("#")[0].strip()
            entries.append([section, m.group(1), value, m.group(3) or ""])
    return entries, notes


def ranges():
    """name -> what node_options.cpp accepts: the third argument of each in.read(...)."""
    text = open(READER).read()
    out = {}
    for m in re.finditer(r'in\.read\("([^"]+)"', text):
        depth, args, current, at = 1, [], "", text.index("(", m.start()) + 1
        while depth:
            c = text[at]
            depth += {"(": 1, "{": 1, "[": 1, ")": -1, "}": -1, "]": -1}.get(c, 0)
            if depth == 1 and c == ",":
                args.append(current)
                current = ""
            elif depth:
                current += c
            at += 1
        args.append(current)
        out[m.group(1)] = describe(args[2] if len(args) > 2 else "")
    return out


def table():
    """The registration parameter table (src/registration/registration_parameters.cpp) as the tools print it."""
    exe = os.path.join(BIN, "cmhanet_register")
    if not os.path.exists(exe):
        sys.exit(f"parameters_doc.py: {exe} is missing: run `make build` first")
    out = subprocess.run([exe, "--parameters"], capture_output=True, text=True, timeout=60, check=True)
    return json.loads(out.stdout)


def table_range(entry):
    """What the table accepts, as the document writes it."""
    if "choices" in entry:
        return " \\| ".join(entry["choices"])
    if "min" not in entry:
        return "—"
    lo, hi = entry["min"], entry["max"]
    fmt = lambda v: f"{v:g}"  # noqa: E731
    if hi is None or hi == float("inf"):
        return f"≥ {fmt(lo)}"
    return f"[{fmt(lo)}, {fmt(hi)}]"


def describe(check):
    check = " ".join(check.split())
    rules = [
        (r"^(?:range|intRange|inRange<\w+>)\(([^,]+), ([^)]+)\)", lambda m: f"[{num(m[1])}, {num(m[2])}]"),
        (r"^above\(([^)]+)\)", lambda m: f"> {num(m[1])}"),
        (r"^atLeast<\w+>\(([^)]+)\)", lambda m: f"≥ {num(m[1])}"),
        (r"^nonNegative\(\)", lambda m: "≥ 0"),
        (r"^fraction\(\)", lambda m: "[0, 1]"),
        (r"^oneOf\(\{(.*)\}\)", lambda m: " \\| ".join(w.strip().strip('"') or '""' for w in m[1].split(","))),
        (r"^frameName\(true\)", lambda m: 'a tf frame name, or "" / none'),
        (r"^frameName\(false\)", lambda m: "a tf frame name"),
        (r"^ParameterCheck<std::vector<double>>", lambda m: "see meaning"),
    ]
    for pattern, text in rules:
        m = re.match(pattern, check)
        if m:
            return text(m)
    return "—" if not check else "see meaning"


def num(text):
    text = text.strip()
    m = re.fullmatch(r"(\d+) \* (\d+)", text)
    if m:
        return str(int(m[1]) * int(m[2]))
    m = re.fullmatch(r"1 << (\d+)", text)
    return str(1 << int(m[1])) if m else text


def type_of(value):
    if value in ("true", "false"):
        return "bool"
    if value.startswith("["):
        return "list of numbers"
    if re.fullmatch(r"-?\d+", value):
        return "int"
    if re.fullmatch(r"-?[\d.]+(e-?\d+)?", value):
        return "double"
    return "string"


def tool_help(name):
    exe = os.path.join(BIN, name)
    if not os.path.exists(exe):
        sys.exit(f"parameters_doc.py: {exe} is missing: run `make build` first")
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    return out.stdout.rstrip()


def render():
    entries, notes = yaml_entries()
    accepted = ranges()
    accepted.update({entry["name"]: table_range(entry) for entry in table()})
    lines = ["# Parameters", "",
             "Generated by `scripts/parameters_doc.py` from `config/cmhanet.yaml` (the values the launch",
             "files load), the registration parameter table (`src/registration/registration_parameters.cpp`,",
             "the same for the node and the tools), `src/ros/node_options.cpp` (the node's own ranges) and",
             "each tool's `--help`; `make test` fails when this file is stale.", "",
             "A node parameter of the wrong type or outside its range is refused with an error naming it",
             "and keeps its default; the others are still taken. Names the node does not know are",
             "reported as warnings (and in the diagnostics). `\"\"` cannot be passed on a roslaunch",
             "command line: `frame_id:=none` and `model:=none` stand for it.", "",
             "## Node parameters (private namespace of `cmhanet_ros/RegistrationNodelet`)", ""]
    section = None
    for sec, name, value, comment in entries:
        if sec != section:
            section = sec
            lines += ["", f"### {sec}", ""]
            for note in notes.get(sec, []):
                lines.append(note)
            if notes.get(sec):
                lines.append("")
            lines += ["| parameter | type | default | accepted | meaning |", "|---|---|---|---|---|"]
        accepted_text = accepted.get(name, "not read by the node")
        lines.append(f"| `{name}` | {type_of(value)} | `{value}` | {accepted_text} | "
                     f"{comment.replace('|', chr(92) + '|')} |")
    lines += ["", "## Command-line tools", "",
              "Every number is range-checked; a bad value exits 2 with a message naming the option.", ""]
    for name in TOOLS:
        lines += [f"### `{name}`", "", "```", tool_help(name), "```", ""]
    return "\n".join(lines).rstrip() + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true")
    args = parser.parse_args()
    text = render()
    if args.check:
        current = open(OUT).read() if os.path.exists(OUT) else ""
        if current != text:
            sys.stdout.writelines(difflib.unified_diff(current.splitlines(True), text.splitlines(True),
                                                       "doc/parameters.md", "generated"))
            print("doc/parameters.md is stale: run scripts/parameters_doc.py", file=sys.stderr)
            return 1
        return 0
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as out:
        out.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
