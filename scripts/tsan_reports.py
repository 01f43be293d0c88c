#!/usr/bin/python3
"""Sorts ThreadSanitizer report files (TSAN_OPTIONS log_path) into the reports
about this package's code and those that lie wholly inside libraries we do not
build (roscpp, boost, nodelet: uninstrumented, their synchronisation is partly
invisible to TSan). A report is ours when, in any of its stacks, the first frame
outside system headers and the sanitizer runtime is in this package's sources.
Prints ours in full; exits 1 when there is one.

    scripts/tsan_reports.py REPORT [REPORT ...]"""
import re
import sys
from collections import Counter

OURS = re.compile(r"/cmhanet_ros/(src|include)/")
SKIP = re.compile(r"libtsan|/usr/include/|/usr/lib/gcc/")


def stacks(report):
    """The frame lists of a report, one per stack."""
    out, current = [], None
    for line in report.splitlines():
        if re.match(r"\s+#\d+ ", line):
            if current is None:
                current = []
                out.append(current)
            current.append(line.strip())
        else:
            current = None
    return out


def first_own_frame(stack):
    return next((frame for frame in stack if not SKIP.search(frame)), "")


def main():
    reports = []
    for path in sys.argv[1:]:
        text = open(path, errors="replace").read()
        # Warnings (races, lock order) and errors (a crash under TSan) alike.
        reports += [m.group(0) for m in re.finditer(r"(WARNING|ERROR): ThreadSanitizer.*?(?=(WARNING|==\d+==ERROR): "
                                                    r"ThreadSanitizer|\Z)", text, re.S)]
    ours, theirs = [], Counter()
    for report in reports:
        tops = [first_own_frame(s) for s in stacks(report)]
        if any(OURS.search(top) for top in tops):
            ours.append(report)
        else:
            module = next((m.group(1) for top in tops for m in [re.search(r"\((lib[\w+.-]+?)\.so", top)] if m), "?")
            theirs[module] += 1
    for report in ours:
        print(report.split("SUMMARY")[0])
    print(f"tsan: {len(ours)} report(s) in this package's code; {sum(theirs.values())} inside other libraries "
          f"({', '.join(f'{m}: {n}' for m, n in theirs.most_common()) or 'none'})")
    return 1 if ours else 0


if __name__ == "__main__":
    sys.exit(main())
