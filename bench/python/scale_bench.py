#!/usr/bin/env python3
"""Design at scale, side by side (BENCHMARKS.md, "Design at scale"; issue 14).

For each point (n_x, s) of the grid, in one run:
  tsfmu      target/release/examples/design_point NX 1 S 1 sin --json --conic P.json: the whole
             certified design in-process (bounds, (47), (55)-(58), the max-margin re-solve when
             --margin asks for it (DesignOptions::margin; auto: controller SDPs of <= 1000 rows),
             h_max, re-check), its controller SDP written to P.json exactly as clarabel got it;
  clarabel, cvxpy-clarabel, cvxpy-scs   bench/python/conic_solve.py on P.json: the identical
             LMI set, each in its own process (time, iterations, status, re-check, max RSS).
Every process has a time limit (--timeout, default 120 s) and is reported as "timeout" over it;
a peer that timed out is not run at the larger points of the same series (n_x at s = 2, s at
n_x = 2: the sizes only grow), so the whole default grid stays within about 15 minutes on a
quiet 2-core machine. Each process's CPU time (user + system, from getrusage of the children)
is recorded next to its wall time: on a loaded machine the CPU time is the one to compare.
Writes the markdown table to --out (default target/bench/scale.md), the rows to
target/bench/scale.json, and prints the table.
Usage: scale_bench.py [--nx 2,4,8,12,16,20] [--s 2,4,8,16,32,64] [--timeout 120] [--smoke]
                      [--margin auto|always|never] [--out FILE]
  (the grid is the n_x series at s = 2 and the s series at n_x = 2)
"""

import argparse
import json
import pathlib
import resource
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
PY = sys.executable
PEERS = ["clarabel", "cvxpy-clarabel", "cvxpy-scs"]


def children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(cmd, timeout):
    """(last JSON line of stdout or None, wall s, CPU s, error or None)."""
    t0, c0 = time.perf_counter(), children_cpu()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    except subprocess.TimeoutExpired:
        # subprocess.run killed and reaped the child: its CPU time is counted.
        return None, time.perf_counter() - t0, children_cpu() - c0, "timeout"
    wall, cpu = time.perf_counter() - t0, children_cpu() - c0
    if p.returncode != 0:
        return None, wall, cpu, (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[-1]
    return json.loads(p.stdout.strip().splitlines()[-1]), wall, cpu, None


def point(nx, s, timeout, out, margin, skip):
    """One grid point; `skip` is the set of peers that timed out earlier in this series."""
    conic = out / f"conic_nx{nx}_s{s}.json"
    exe = str(ROOT / "target/release/examples/design_point")
    cmd = [exe, str(nx), "1", str(s), "1", "sin", "--json", "--conic", str(conic), "--margin", margin]
    r, wall, cpu, err = run(cmd, timeout)
    row = {"nx": nx, "s": s, "tsfmu": r, "tsfmu_wall_s": wall, "tsfmu_cpu_s": cpu, "tsfmu_error": err, "peers": {}}
    if r is None or not conic.exists():
        return row
    for peer in PEERS:
        if peer in skip:
            row["peers"][peer] = {"result": None, "wall_s": None, "cpu_s": None, "error": "skipped (timeout at a smaller size)"}
            continue
        pr, pwall, pcpu, perr = run([PY, str(ROOT / "bench/python/conic_solve.py"), str(conic), peer], timeout)
        row["peers"][peer] = {"result": pr, "wall_s": pwall, "cpu_s": pcpu, "error": perr}
        if perr == "timeout":
            skip.add(peer)
    conic.unlink()
    return row


def fmt_t(x):
    return "-" if x is None else (f"{x:.3g}" if x < 100 else f"{x:.0f}")


def margin_cell(t):
    m = t.get("margin_value")
    return "-" if m is None else f"{m:.2e} ({'max-margin' if t.get('margin_verified') else 'own'})"


def peer_cell(peer, p):
    pr = p.get("result")
    if pr is None:
        return p.get("error") or "-"
    ok = "pass" if pr["recheck"] else f"FAIL ({pr['min_eig']:.1e})"
    if peer == "clarabel":
        return f"{fmt_t(pr['solve_s'])}, {fmt_t(p['cpu_s'])}, {pr['iterations']}, {ok} ({pr['status']})"
    return f"{fmt_t(pr['solve_s'])} / {fmt_t(pr['total_s'])}, {fmt_t(p['cpu_s'])}, {pr['iterations']}, {ok} ({pr['status']})"


def table(rows):
    head = (
        "| n_x | s | tsfmu design: wall, CPU [s] | its controller SDP: rows, PSD cones, it, solve [s] | certified "
        "| margin (re-solved?) | RSS [MB] | clarabel (py): solve, process CPU [s], it, re-check "
        "| cvxpy+Clarabel: solve / total, process CPU [s], it, re-check | cvxpy+SCS: solve / total, process CPU [s], it, re-check "
        "| RSS py [MB] |"
    )
    lines = [head, "|" + " --- |" * 11]
    for r in rows:
        t = r["tsfmu"]
        if t is None:
            lines.append(f"| {r['nx']} | {r['s']} | {r['tsfmu_error']} ({fmt_t(r['tsfmu_cpu_s'])} s CPU) | | | | | | | | |")
            continue
        c = t["sdps"][0]
        cones = c["size"]["psd"]
        big = max(cones) if cones else 0
        ctrl = f"{c['rows']}, {cones.count(big)}x{big} + {len(cones) - cones.count(big)}, {c['iterations']}, {fmt_t(c['solve_s'])}"
        cells = [peer_cell(peer, r["peers"].get(peer, {})) for peer in PEERS]
        rss = [p["result"]["max_rss_kb"] / 1024 for p in r["peers"].values() if p.get("result")]
        lines.append(
            f"| {r['nx']} | {r['s']} | {fmt_t(t['design_s'])}, {fmt_t(r['tsfmu_cpu_s'])} | {ctrl} | {'yes' if t['passed'] else 'no'} "
            f"| {margin_cell(t)} | {t['max_rss_kb'] / 1024:.0f} | {' | '.join(cells)} | {', '.join(f'{x:.0f}' for x in rss)} |"
        )
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nx", default="2,4,8,12,16,20")
    ap.add_argument("--s", default="2,4,8,16,32,64")
    ap.add_argument("--timeout", type=float, default=120.0, help="per process (tsfmu and each peer), s")
    ap.add_argument("--smoke", action="store_true", help="n_x = 2, 4 and s = 2, 4 only")
    ap.add_argument("--margin", default="auto", choices=["auto", "always", "never"],
                    help="design_point --margin: the max-margin re-solve of the certificate")
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "target/bench/scale.md",
                    help="the markdown table is written here")
    a = ap.parse_args()
    nxs = [2, 4] if a.smoke else [int(v) for v in a.nx.split(",")]
    ss = [2, 4] if a.smoke else [int(v) for v in a.s.split(",")]
    out = ROOT / "target/bench"
    out.mkdir(parents=True, exist_ok=True)
    series = [[(nx, 2) for nx in nxs], [(2, s) for s in ss if (2, s) not in [(nx, 2) for nx in nxs]]]
    rows, t0 = [], time.perf_counter()
    for grid in series:
        skip = set()
        for nx, s in grid:
            r = point(nx, s, a.timeout, out, a.margin, skip)
            rows.append(r)
            t = r["tsfmu"]
            done = fmt_t(t["design_s"]) if t else r["tsfmu_error"]
            print(f"n_x {nx} s {s}: tsfmu {done} ({time.perf_counter() - t0:.0f} s so far)", file=sys.stderr)
    (out / "scale.json").write_text(json.dumps(rows, indent=1))
    text = table(rows)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(text + "\n")
    print(text)
    print(f"table written to {a.out}; whole run {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    bad = [
        (r["nx"], r["s"], peer)
        for r in rows
        for peer, p in r["peers"].items()
        if p.get("result") and r["tsfmu"]["passed"] and peer == "clarabel" and not p["result"]["recheck"]
    ]
    if a.smoke and (any(r["tsfmu"] is None or not r["tsfmu"]["passed"] for r in rows) or bad):
        sys.exit(f"smoke: a point failed: {bad or [r['tsfmu_error'] for r in rows]}")


if __name__ == "__main__":
    main()
