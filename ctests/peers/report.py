#!/usr/bin/env python3
"""Generate the peer comparison report, docs/peers_report.md, and its pile pictures
(docs/figures/peers/*.svg), from the committed reference data only (no peer needed).

    python3 ctests/peers/report.py [--only collisions,static,dipoles,pile,avalanches,cost]
                                   [--seeds N] [--jobs N] [--out docs/peers_report.md]

It builds magpile (cargo build --release), compiles the C comparison programs of ctests/peers/
against the static library exactly as `cargo test --test peers` does (C99, warnings as errors),
runs each on ctests/peers/reference/ and puts its side-by-side table and its verdict in the
report; measures the angle of repose and roughness of every committed final pile snapshot and
of magpile's own seeds with `magpile surface` (the same analysis for every code) and draws the
set (a), f = 0 pile of every code with it; and tabulates the committed cost benchmark files.
The programs run side by side (--jobs, default all cores); the whole report takes about 55
minutes of CPU (the piles: 6 magpile seeds of 1000 insertions for each of three cases, 8 seeds
of 3000 insertions for the avalanches, the longest single program at ~35 min). --only makes a partial
report, which says which sections it left out. docs/peers.md explains every benchmark and reads
the numbers; this file only gathers them.
"""

import argparse
import concurrent.futures
import datetime
import glob
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
REF = os.path.join(HERE, "reference")
DEFAULT_REF = REF
SECTIONS = ["collisions", "static", "dipoles", "pile", "avalanches", "cost"]
PILE_CASES = [("a", "0"), ("b", "0"), ("a", "6")]  # as tests/peers.rs
NATIVE_LIBS = ["-lpthread", "-ldl", "-lm", "-lrt", "-lgcc_s", "-lc"]  # tests/common/mod.rs


def sh(cmd, cwd=ROOT):
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def build(work):
    rc, out, err = sh(["cargo", "build", "--release", "--lib", "--bin", "magpile"])
    if rc != 0:
        raise SystemExit("cargo build --release failed:\n" + err[-3000:])
    lib = os.path.join(ROOT, "target", "release", "libmagpile.a")
    exe = os.path.join(ROOT, "target", "release", "magpile")
    programs = {}
    cc = os.environ.get("CC", "cc")
    for name in ["peer_collisions", "peer_static", "peer_dipoles", "peer_pile", "peer_avalanches"]:
        path = os.path.join(work, name)
        cmd = [cc, "-std=c99", "-Wall", "-Werror", "-O2", "-I", os.path.join(ROOT, "include"),
               "-I", os.path.join(ROOT, "ctests"), os.path.join(HERE, name + ".c"), lib,
               *NATIVE_LIBS, "-o", path]
        rc, out, err = sh(cmd)
        if rc != 0:
            raise SystemExit(f"compiling {name} failed:\n{err[-3000:]}")
        programs[name] = path
    return programs, exe


def run_program(path, args):
    """Runs a comparison program; returns (passed, stdout + any failed checks from stderr)."""
    rc, out, err = sh([path, REF, *args])
    text = out.rstrip("\n")
    if err.strip():
        text += "\n" + err.rstrip("\n")
    return rc == 0, text


def verdict(ok):
    return "**all checks passed**" if ok else "**FAILED** (the failed checks are at the end of the block)"


def header_field(path, key):
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                break
            if line.startswith(f"# {key}: "):
                return line[len(key) + 4:].strip()
    return None


def param(path, name):
    with open(path) as f:
        for line in f:
            if line.startswith(f"# param {name} = "):
                return line.split("=", 1)[1].strip()
    return None


def surface(exe, snapshot, bottom_length, svg=None):
    cmd = [exe, "surface", "--bottom-length", repr(bottom_length)]
    if svg:
        cmd += ["--svg", svg]
    # Run beside the file with its bare name: the picture's title names the file, not a path.
    rc, out, err = sh(cmd + [os.path.basename(snapshot)], cwd=os.path.dirname(os.path.abspath(snapshot)))
    if rc != 0:
        raise SystemExit(f"magpile surface failed on {snapshot}:\n{err[-2000:]}")
    s = json.loads(out)
    if s.get("error"):
        raise SystemExit(f"magpile surface on {snapshot}: {s['error']}")
    grains = sum(1 for line in open(snapshot) if line.strip() and not line.startswith("#"))
    return s["angle_deg"], s["roughness_d"], grains


def case_suffix(f):
    """The file-name part of a pile case's force ratio: "" at f = 0, "-f<f>" above."""
    return "" if f == "0" else f"-f{f}"


def case_force_ratio(path):
    """The f of a pile reference file from its name (pile_<set>_<case>[-f<f>][-rm<N>]...)."""
    m = re.search(r"-f([0-9.]+)", os.path.basename(path))
    return m.group(1) if m else "0"


def read_series(path):
    """(insertion, grains in the system, outflow total) rows of a `_series.txt` file (the peers'
    or peer_pile's: columns step grains_in_system frozen outflow_total, one row per insertion)."""
    rows = []
    for line in open(path):
        if line.startswith("#") or not line.strip():
            continue
        v = line.split()
        rows.append((len(rows) + 1, int(float(v[1])), int(float(v[3]))))
    return rows


def outflow_rate(rows, interval_s):
    """Grains leaving per second over the last third of the insertions (after the pile is built:
    the first outflow comes after about half of a 1000-insertion run)."""
    if len(rows) < 3:
        return float("nan")
    a, b = rows[2 * len(rows) // 3 - 1], rows[-1]
    return (b[2] - a[2]) / ((b[0] - a[0]) * interval_s)


COLORS = {"lammps-gs": "#d62728", "lammps": "#ff7f0e", "yade": "#2ca02c", "liggghts": "#1f77b4"}


def series_svg(path, title, magpile, peers):
    """A line chart of the grains in the system against the insertions: magpile's seeds thin
    grey, each peer run in its colour (several draws of one peer share it)."""
    W, H, L, R, T, B = 640, 360, 60, 150, 30, 45
    curves = [(rows, "#999999", 1.0) for rows in magpile] + \
             [(rows, COLORS.get(peer, "#000000"), 2.0) for peer, rows in peers]
    xmax = max((r[-1][0] for r, _, _ in curves if r), default=1)
    ymax = max((max(v[1] for v in r) for r, _, _ in curves if r), default=1)
    ymax = ((ymax // 100) + 1) * 100
    sx = lambda x: L + (W - L - R) * x / xmax
    sy = lambda y: H - B - (H - T - B) * y / ymax
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<text x="{L}" y="18" font-size="14">{title}</text>',
           f'<line x1="{L}" y1="{H - B}" x2="{W - R}" y2="{H - B}" stroke="black"/>',
           f'<line x1="{L}" y1="{T}" x2="{L}" y2="{H - B}" stroke="black"/>']
    for k in range(0, 6):
        x = xmax * k / 5
        out.append(f'<text x="{sx(x):.1f}" y="{H - B + 16}" text-anchor="middle">{x:.0f}</text>')
        y = ymax * k / 5
        out.append(f'<text x="{L - 6}" y="{sy(y) + 4:.1f}" text-anchor="end">{y:.0f}</text>')
    out.append(f'<text x="{(L + W - R) / 2}" y="{H - 8}" text-anchor="middle">insertions</text>')
    out.append(f'<text x="14" y="{(T + H - B) / 2}" transform="rotate(-90 14 {(T + H - B) / 2})" '
               'text-anchor="middle">grains in the system</text>')
    for rows, color, width in curves:
        pts = " ".join(f"{sx(i):.1f},{sy(n):.1f}" for i, n, _ in rows)
        out.append(f'<polyline fill="none" stroke="{color}" stroke-width="{width}" points="{pts}"/>')
    legend = [("magpile seeds", "#999999")] + [(p, COLORS.get(p, "#000000"))
                                               for p in dict.fromkeys(p for p, _ in peers)]
    for k, (label, color) in enumerate(legend):
        y = T + 10 + 18 * k
        out.append(f'<line x1="{W - R + 10}" y1="{y}" x2="{W - R + 30}" y2="{y}" stroke="{color}" stroke-width="2"/>')
        out.append(f'<text x="{W - R + 36}" y="{y + 4}">{label}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def block(text):
    return "```\n" + text + "\n```\n"


def main():
    global REF
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default=",".join(SECTIONS))
    ap.add_argument("--seeds", type=int, default=6, help="magpile seeds per pile case (2-8)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                    help="comparison programs run at once (default: all cores)")
    ap.add_argument("--reference", default=REF, help=argparse.SUPPRESS)  # for testing the script
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "peers_report.md"))
    a = ap.parse_args()
    REF = os.path.abspath(a.reference)
    only = [s for s in a.only.split(",") if s]
    for s in only:
        if s not in SECTIONS:
            raise SystemExit(f"--only: unknown section {s!r} (one of {', '.join(SECTIONS)})")
    if not 2 <= a.seeds <= 8:
        raise SystemExit("--seeds must be 2 to 8 (peer_pile.c's limit)")
    out_path = os.path.abspath(a.out)
    os.makedirs(os.path.dirname(out_path), exist_ok=True)
    fig_dir = os.path.join(os.path.dirname(out_path), "figures", "peers")
    work = tempfile.mkdtemp(prefix="peers-report-")
    programs, exe = build(work)
    rc, commit, _ = sh(["git", "describe", "--always", "--dirty"])
    rc, version, _ = sh([exe, "--version"])
    cmdline = "python3 ctests/peers/report.py" + (f" --only {a.only}" if a.only != ",".join(SECTIONS) else "") \
        + (f" --seeds {a.seeds}" if a.seeds != 6 else "")
    now = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")

    md = ["# Peer comparison report (generated)\n",
          f"Generated by `{cmdline}` on {now}, {version.strip() or 'magpile (version unknown)'} at commit "
          f"`{commit.strip()}`, from the "
          + ("committed reference data in `ctests/peers/reference/` " if REF == DEFAULT_REF
             else f"reference data in `{REF}` (not the committed ones) ")
          + "(no peer code runs here; `python3 ctests/peers/run_peers.py` regenerates the references "
          "where the peers are installed). Every table below is printed by a C program of "
          "`ctests/peers/` that links libmagpile, runs magpile through its C API on the benchmark "
          "and compares with the references, the same programs `cargo test --release --test peers` "
          "runs; `docs/peers.md` describes each benchmark, every deviation a peer forces, and reads "
          "the numbers.\n"]
    left_out = [s for s in SECTIONS if s not in only]
    if left_out:
        md.append(f"**Partial report**: sections left out: {', '.join(left_out)}.\n")

    versions = {}
    for path in sorted(glob.glob(os.path.join(REF, "*.txt"))):
        peer = header_field(path, "peer")
        if peer:
            versions.setdefault((peer, header_field(path, "version")), []).append(
                (header_field(path, "date") or "?")[:10])
    md.append("| peer | version | reference files dated |\n|---|---|---|")
    for (peer, ver), dates in sorted(versions.items()):
        md.append(f"| {peer} | {ver} | {min(dates)} to {max(dates)} ({len(dates)} files) |")
    md.append("")
    summary_at = len(md)

    summary = []
    snaps = os.path.join(work, "snaps")
    os.makedirs(snaps, exist_ok=True)
    # Every comparison program's run, started at once, a.jobs at a time (the piles take minutes).
    runs = []
    if "collisions" in only:
        runs.append(("peer_collisions", ()))
    if "static" in only:
        runs.append(("peer_static", ()))
    if "dipoles" in only:
        runs.append(("peer_dipoles", ()))
    if "pile" in only:
        for pile_set, f in PILE_CASES:
            fs = case_suffix(f)
            runs.append(("peer_pile", (str(a.seeds), os.path.join(snaps, f"pile_{pile_set}{fs}_magpile"),
                                       pile_set, f)))
    if "avalanches" in only:
        runs.append(("peer_avalanches", ("8",)))
    # The longest first (the avalanches, then the piles), so that it does not start last.
    runs.reverse()
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs)
    futures = {r: pool.submit(run_program, programs[r[0]], list(r[1])) for r in runs}

    def section(title, name, args, lead, shown=None):
        ok, text = futures[(name, tuple(args))].result()
        summary.append((title, f"`{name}{' ' + shown if shown else ''}`", ok))
        md.extend([f"## {title}\n", lead + "\n", verdict(ok) + "\n", block(text)])

    if "collisions" in only:
        section("1–2. Head-on and oblique collisions", "peer_collisions", [],
                "Contact steps and restitution e of head-on grain–grain and grain–wall impacts; "
                "tangential restitution vt'/vt and spin ωR/vt of oblique wall impacts. Tight "
                "tolerances for LAMMPS (same contact law), the model differences for LIGGGHTS and "
                "YADE (Hertz–Mindlin, tangential spring) as documented.")
    if "static" in only:
        section("3. Static pile", "peer_static", [],
                "Committed disks settled under gravity in every code; final positions and contact "
                "forces compared statistically.")
    if "pile" in only:
        for pile_set, f in PILE_CASES:
            fs = case_suffix(f)
            section(f"4. The paper's pile, set ({pile_set}), f = {f}", "peer_pile",
                    [str(a.seeds), os.path.join(snaps, f"pile_{pile_set}{fs}_magpile"), pile_set, f],
                    "Grains in the system, frozen on the bottom, outflow and first outflow after "
                    "the same number of insertions: each peer case (the mean of its draws) against "
                    f"the scatter of {a.seeds} magpile seeds, two-sided for LAMMPS with the slip "
                    "damping matched at rest (`lammps-gs`), one-sided where a known model "
                    "difference pushes the pile one way.",
                    shown=f"REF {a.seeds} PREFIX {pile_set} {f}")
        # The angle of repose and roughness of every final snapshot, by magpile's analysis.
        rows = []
        for pile_set, f in PILE_CASES:
            fs = case_suffix(f)
            # The snapshots "<prefix>_<seed>.txt", not the count series "<prefix>_<seed>_series.txt".
            mags = sorted(p for p in glob.glob(os.path.join(snaps, f"pile_{pile_set}{fs}_magpile_*.txt"))
                          if not p.endswith("_series.txt"))
            refs = sorted(p for p in glob.glob(os.path.join(REF, f"pile_{pile_set}_*_final.txt"))
                          if case_force_ratio(p) == f)
            if not refs:
                continue
            bottom = float(param(refs[0], "bottom_length"))
            vals = [surface(exe, m, bottom) for m in mags]
            if vals:
                ang = [v[0] for v in vals]
                rough = [v[1] for v in vals]
                # peer_pile runs magpile for as many insertions as the case's draw-1 references
                ins = param(os.path.join(REF, f"pile_{pile_set}_lammps-gs{fs}_series.txt"), "insertions")
                rows.append((f"({pile_set})", f, f"magpile, {len(vals)} seeds", ins or "?",
                             f"{statistics.mean(ang):.2f} ± {statistics.stdev(ang):.2f}",
                             f"{statistics.mean(rough):.3f} ± {statistics.stdev(rough):.3f}",
                             f"{statistics.mean(v[2] for v in vals):.0f}",
                             ", ".join(f"{x:.2f}" for x in ang)))
            for p in refs:
                angle, rough, grains = surface(exe, p, bottom)
                case = os.path.basename(p)[len(f"pile_{pile_set}_"):-len("_final.txt")]
                rows.append((f"({pile_set})", f, case, param(p, "insertions") or "?", f"{angle:.2f}",
                             f"{rough:.3f}", f"{grains}", ""))
        md.append("## 4. Angle of repose and roughness of the final piles\n")
        md.append("Every code's final snapshot (one per run, `x y r` files) through the same "
                  "analysis, `magpile surface --bottom-length L FILE` (weighted alpha shape, "
                  "α = D̄², the paper's rule). One snapshot's angle scatters with the avalanches "
                  "(a few degrees between magpile's seeds), so single peer runs are read against "
                  "that scatter; `tests/peers.rs` checks YADE steeper and LIGGGHTS flatter, "
                  "one-sided, and prints the LAMMPS ones.\n")
        md.append("| set | f | code / case | insertions | angle (deg) | roughness (D̄) | grains | magpile seeds (deg) |")
        md.append("|---|---:|---|---:|---:|---:|---:|---|")
        for r in rows:
            md.append("| " + " | ".join(r) + " |")
        md.append("")
        # The grains in the system against time, and the outflow rate, for every pile case.
        os.makedirs(fig_dir, exist_ok=True)
        md.append("## 4. Grains in the system versus time, and the outflow rate\n")
        md.append("The count after every insertion (one per 3000 steps, 15 ms) of magpile's seeds "
                  "(`peer_pile`'s runs above) and of every peer run (each draw its own line); the "
                  "outflow rate is the grains that left per second over the last third of the "
                  "insertions, when every code's pile is built and flows (magpile: mean ± sd of "
                  "the seeds; a peer: the mean of its draws, each draw in brackets). Not a check: "
                  "`peer_pile` compares the end values.\n")
        md.append("| set | f | code / case | runs | outflow rate (grains/s) |")
        md.append("|---|---:|---|---:|---|")
        drawn = []
        for pile_set, f in PILE_CASES:
            fs = case_suffix(f)
            mags = [read_series(p) for p in sorted(glob.glob(
                os.path.join(snaps, f"pile_{pile_set}{fs}_magpile_*_series.txt")))]
            refs = sorted(p for p in glob.glob(os.path.join(REF, f"pile_{pile_set}_*_series.txt"))
                          if case_force_ratio(p) == f and "-rm" not in os.path.basename(p))
            if not mags or not refs:
                continue
            interval_s = 3000 * 5e-6
            peers = []
            for p in refs:
                case = os.path.basename(p)[len(f"pile_{pile_set}_"):-len("_series.txt")]
                peer = re.sub(r"(-f[0-9.]+)?(_draw[0-9]+)?$", "", case)
                peers.append((peer, read_series(p)))
            rates = [outflow_rate(r, interval_s) for r in mags]
            md.append(f"| ({pile_set}) | {f} | magpile | {len(rates)} | "
                      f"{statistics.mean(rates):.1f} ± {statistics.stdev(rates):.1f} |")
            for peer in dict.fromkeys(p for p, _ in peers):
                rs = [outflow_rate(r, interval_s) for q, r in peers if q == peer]
                each = f" ({', '.join(f'{x:.1f}' for x in rs)})" if len(rs) > 1 else ""
                md.append(f"| ({pile_set}) | {f} | {peer} | {len(rs)} | {statistics.mean(rs):.1f}{each} |")
            svg = os.path.join(fig_dir, f"counts_{pile_set}{fs}.svg")
            series_svg(svg, f"set ({pile_set}), f = {f}: grains in the system", mags, peers)
            drawn.append((pile_set, f, svg))
        md.append("")
        for pile_set, f, svg in drawn:
            rel = os.path.relpath(svg, os.path.dirname(out_path))
            md.append(f"![set ({pile_set}), f = {f}]({rel})\n")
        # Pictures: set (a), f = 0, draw 1 of every code, and magpile's seed 1.
        md.append("## 4. The set (a), f = 0 pile of every code\n")
        md.append("After 1000 insertions; `magpile surface --svg` draws each (surface grains "
                  "black; no frozen flags in the peers' files, so no base is greyed in any).\n")
        pictures = [("magpile (seed 1)", os.path.join(snaps, "pile_a_magpile_1.txt"), "magpile")]
        for case in ["lammps-gs", "lammps", "yade", "liggghts"]:
            pictures.append((case, os.path.join(REF, f"pile_a_{case}_final.txt"), case))
        for label, path, stem in pictures:
            if not os.path.exists(path):
                continue
            svg = os.path.join(fig_dir, f"pile_a_{stem}.svg")
            angle, rough, grains = surface(exe, path, 51.25 * 0.8e-3, svg)
            rel = os.path.relpath(svg, os.path.dirname(out_path))
            md.append(f"**{label}**: {grains} grains, angle {angle:.2f}°, roughness {rough:.3f} D̄\n")
            md.append(f"![{label}]({rel})\n")

    if "avalanches" in only:
        section("4. Avalanches of the set (a), f = 0 pile (LAMMPS)", "peer_avalanches", ["8"],
                "LAMMPS's outflow events (grains removed every 100 steps, "
                "`PEERS_PILE_REMOVAL_EVERY=100`) and magpile's, put on the same 100-step grid, "
                "through magpile's avalanche detector (3000-step gap); avalanches after the first "
                "third of the run; LAMMPS's run against the scatter of 8 magpile seeds (why 8: "
                "`peer_avalanches.c`).",
                shown="REF 8")

    if "dipoles" in only:
        section("5. Two dipoles (LAMMPS)", "peer_dipoles", [],
                "Force and torque on grain 2 from grain 1; magpile has no dipole torque (the "
                "paper's model), LAMMPS's `lj/cut/dipole/cut` does.")

    if "cost" in only:
        md.append("## 6. Cost on the same steady piles\n")
        md.append("From the committed cost files (`python3 ctests/peers/run_peers.py --bench cost`, "
                  "every code in one invocation, one core, one process at a time). ns per "
                  "particle-step of each code's own timed loop; k = steps between dipole "
                  "evaluations (LAMMPS: `run_style respa 2 k`).\n")
        for path in sorted(glob.glob(os.path.join(REF, "cost*.txt"))):
            cols = None
            data = []
            machine = header_field(path, "machine") or "(machine not recorded)"
            for line in open(path):
                if line.startswith("# columns: "):
                    cols = line[len("# columns: "):].split()
                elif not line.startswith("#") and line.strip():
                    data.append(dict(zip(cols, line.split())))
            md.append(f"**`{os.path.relpath(path, ROOT)}`**, {header_field(path, 'date')}, {machine}\n")
            md.append("| f | k | grains | code | ns / particle-step (CPU) | peer / magpile, CPU (wall if the peer gives no CPU time) |")
            md.append("|---:|---:|---:|---|---:|---:|")
            mag = {(r["f"], r["k"]): r for r in data if r["code"] == "magpile"}
            for r in data:
                ratio = ""
                m = mag.get((r["f"], r["k"]))
                if r["code"] != "magpile" and m:
                    if r["ns_per_particle_step_cpu"] != "-":
                        ratio = f"{float(r['ns_per_particle_step_cpu']) / float(m['ns_per_particle_step_cpu']):.1f}"
                    else:
                        ratio = f"{float(r['ns_per_particle_step']) / float(m['ns_per_particle_step']):.1f} (wall)"
                md.append(f"| {r['f']} | {r['k']} | {r['grains']} | {r['code']} | "
                          f"{r['ns_per_particle_step']} ({r['ns_per_particle_step_cpu']}) | {ratio} |")
            md.append("")

    if summary:
        table = ["## Summary\n", "| benchmark | program | result |", "|---|---|---|"]
        for title, prog, ok in summary:
            table.append(f"| {title} | {prog} | {'passed' if ok else '**failed**'} |")
        table.append("")
        md[summary_at:summary_at] = table  # after the provenance and the versions table
    with open(out_path, "w") as f:
        f.write("\n".join(md).rstrip("\n") + "\n")
    shutil.rmtree(work, ignore_errors=True)
    print(f"wrote {os.path.relpath(out_path, ROOT)}"
          + ("" if all(ok for _, _, ok in summary) else " (some comparisons FAILED)"))


if __name__ == "__main__":
    sys.dont_write_bytecode = True
    main()
