#!/usr/bin/env python3
"""Re-detects the precursors of a finished size ensemble under other parameters of the averaged
rule, offline (`grainscope events FILE --dry-run --json --set events.KEY=V`: the run files are
not touched), and counts per N those before failure as the study does (not into failure, f/f0
below the failure load). Writes rule.csv (a row per case and setting) and prints mean, sd and
standard error per setting and N.

    docs/ensembles/rule_sweep.py STUDY_DIR [OUT.csv]      (STUDY_DIR: where make.sh ran the study)

GRAINSCOPE overrides the binary (default build/app/grainscope). About 3 minutes for the 56
cases of ensemble.toml here.
"""
import csv, json, math, os, subprocess, sys

SETTINGS = [  # (threshold, significance); the rule's defaults are 0.1 and 8
    ("0.1", "8"), ("0.1", "0"), ("0.1", "4"), ("0.1", "16"), ("0.05", "8"), ("0.2", "8")]


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    study = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else "rule.csv"
    gs = os.environ.get("GRAINSCOPE", "build/app/grainscope")
    with open(os.path.join(study, "study.csv")) as f:
        cases = [c for c in csv.DictReader(f) if c["status"] == "done"]
    rows = []
    for c in cases:
        ff = float(c["failure_f_over_f0"])
        for th, sg in SETTINGS:
            r = subprocess.run([gs, "events", os.path.join(study, c["id"] + ".h5"), "--dry-run", "--json",
                                "--set", "events.threshold=" + th, "--set", "events.significance=" + sg],
                               capture_output=True, text=True)
            if r.returncode != 0:
                sys.exit(f"{c['id']}: grainscope events failed: {r.stderr.strip()}")
            d = json.loads(r.stdout)
            before = [e for e in d["precursors"]
                      if not e["into_failure"] and (math.isnan(ff) or e["f_over_f0"] < ff)]
            first = min((e["f_over_f0"] for e in before), default=float("nan"))
            # With the rule's defaults the rebuilt table must be the one the run recorded.
            if (th, sg) == ("0.1", "8") and not d["identical"]:
                sys.exit(f"{c['id']}: the rebuilt table differs from the recorded one: {d['differences']}")
            rows.append({"id": c["id"], "n": int(float(c["n"])), "threshold": th, "significance": sg,
                         "before_failure": len(before), "first_f_over_f0": first})
    with open(out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"{len(cases)} cases, {len(SETTINGS)} settings: {out}")
    print("| threshold | significance | N | cases | precursors before failure: mean ± sd (± se) | f/f0 at the first |")
    print("|---|---|---|---|---|---|")
    for th, sg in SETTINGS:
        for n in sorted({r["n"] for r in rows}):
            v = [r["before_failure"] for r in rows if r["n"] == n and (r["threshold"], r["significance"]) == (th, sg)]
            fs = [r["first_f_over_f0"] for r in rows if r["n"] == n and (r["threshold"], r["significance"]) == (th, sg)
                  and not math.isnan(r["first_f_over_f0"])]
            m = sum(v) / len(v)
            sd = math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1)) if len(v) > 1 else float("nan")
            fm = sum(fs) / len(fs) if fs else float("nan")
            fsd = math.sqrt(sum((x - fm) ** 2 for x in fs) / (len(fs) - 1)) if len(fs) > 1 else float("nan")
            print(f"| {th} | {sg} | {n} | {len(v)} | {m:.1f} ± {sd:.1f} (± {sd / math.sqrt(len(v)):.1f}) "
                  f"| {fm:.3f} ± {fsd:.3f} |")


if __name__ == "__main__":
    main()
