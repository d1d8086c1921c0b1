#!/usr/bin/env python3
"""Compares two outputs of `cargo run --release -p m2acd-scene --example verdicts`.

Every verdict (is_valid, contacts, motion_valid) must be equal; minimum distances may differ by
round-off only (``--tol``, default 1e-12 m), and the closest pair only where its distance ties
with the other's within that tolerance. Exit code 1 on any other difference."""
import argparse
import re
import sys


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--tol", type=float, default=1e-12)
    a = ap.parse_args()
    old = open(a.old).read().splitlines()
    new = open(a.new).read().splitlines()
    if len(old) != len(new):
        print(f"{len(old)} vs {len(new)} lines")
        return 1
    pat = re.compile(r"^(.*) min=(\S+) (.*)$")
    bad = 0
    dmax = 0.0
    pair_changes = 0
    for o, n in zip(old, new):
        if o == n:
            continue
        mo, mn = pat.match(o), pat.match(n)
        if mo and mn and mo.group(1) == mn.group(1):
            do, dn = float(mo.group(2)), float(mn.group(2))
            diff = abs(do - dn) if do != dn else 0.0
            if diff <= a.tol:
                dmax = max(dmax, diff)
                if mo.group(3) != mn.group(3):
                    pair_changes += 1
                continue
        bad += 1
        if bad <= 20:
            print("old:", o)
            print("new:", n)
    print(
        f"{len(old)} lines, {bad} differ beyond round-off; largest distance change "
        f"{dmax:.3e} m; closest pair renamed at a tie: {pair_changes}"
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
