"""Instructions (callgrind's Ir, independent of machine load) of two profiles of the same run,
summed by component, side by side: the FMI layer of both FMUs (fmi2_export), the models (both
FMUs' ts_model, controller_model, plant_model code), libm, the host binary's unpacking and its
master/importer/recording (`tsfmu` or a bench example), the loader and libc. Used for BENCHMARKS.md "Restructuring before
and after"; callgrind names functions without the object when two FMU binaries share a name, so
the two FMUs are summed together, and components are told apart by function name.

    python bench/python/callgrind_groups.py BEFORE.callgrind.out AFTER.callgrind.out
"""
import re
import subprocess
import sys
from collections import defaultdict

LINE = re.compile(r"\s*([\d,]+) \([ \d.]+%\)\s+(.*?):(.*) \[(.*)\]$")
UNPACKING = ("zlib_rs", "crc32fast", "zip::", "adler")


def component(function, obj):
    # By function name first: callgrind files a function under one object when several binaries
    # hold the same name (the bench example links ts_model too).
    if function.startswith(("fmi2_export::", "fmi2")):
        return "FMI layer of both FMUs (fmi2_export)"
    if function.startswith(("ts_model::", "controller_model::", "plant_model::", "<controller_model", "<plant_model")):
        return "models (observer, control, plant RK4, expressions)"
    if function.startswith(UNPACKING):
        return "host: unpacking the FMUs"
    if "libm" in obj:
        return "libm (the plant's sin, cos)"
    if "/target/release/" in obj or "binaries/linux64" in obj:
        return "host: master, FMI importer, recording (tsfmu or the bench example)"
    return "loader and libc"


def totals(path):
    out = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100", path],
                         capture_output=True, text=True, check=True).stdout
    sums = defaultdict(int)
    for line in out.splitlines():
        m = LINE.match(line)
        if m:
            sums[component(m.group(3), m.group(4))] += int(m.group(1).replace(",", ""))
    return sums


def main():
    before, after = totals(sys.argv[1]), totals(sys.argv[2])
    print("| component | before [Ir] | after [Ir] | after / before |")
    print("|---|---|---|---|")
    for k in sorted(set(before) | set(after)):
        print(f"| {k} | {before[k]:,} | {after[k]:,} | {after[k] / before[k]:.3f} |")
    b, a = sum(before.values()), sum(after.values())
    print(f"| total | {b:,} | {a:,} | {a / b:.3f} |")


if __name__ == "__main__":
    main()
