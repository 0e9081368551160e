"""Mutation testing of the modules a change touches, with mutmut, in a scratch copy of the checkout.

    make mutation MUTATE=antenna_drake/control/wind.py TESTS="tests/test_wind.py tests/test_formulas_control.py"
    python tools/mutation.py --mutate antenna_drake/control/wind.py --tests tests/test_wind.py [--keep DIR]

MUTATE: modules (comma or space separated); TESTS: the test files that should kill their mutants (default: every
test file whose name shares a word with a module's name, else the whole suite). The tracked files are copied to a
scratch folder, mutmut is configured there (setup.cfg), and the working tree is never touched. The score printed
at the end is killed / (killed + survived) per module and in total; timeouts count as killed (the test noticed),
"no tests" mutants as survivors. The survivors are listed with ``mutmut show NAME`` diffs in the log folder.

Exit status: 0 when mutmut ran (whatever the score), 2 for bad arguments, 1 when mutmut itself failed.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KILLED = {"killed", "timeout", "caught by type check", "segfault"}
SURVIVED = {"survived", "no tests"}


def _split(text: str) -> list[str]:
    return [p for p in re.split(r"[,\s]+", text or "") if p]


def _default_tests(modules: list[str]) -> list[str]:
    words = {w for m in modules for w in re.split(r"[_/.]", Path(m).stem) if len(w) > 3}
    found = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tests").glob("test_*.py")
                   if words & set(re.split(r"[_.]", p.stem)))
    return found or ["tests"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mutate", default=os.environ.get("MUTATE", ""), help="modules to mutate (MUTATE)")
    ap.add_argument("--tests", default=os.environ.get("TESTS", ""), help="test files to run (TESTS)")
    ap.add_argument("--keep", default="", help="keep the scratch copy and its results in this new folder")
    ap.add_argument("--max-children", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args(argv)
    modules = _split(a.mutate)
    if not modules:
        print("mutation: name the modules to mutate: MUTATE=antenna_drake/control/wind.py (or --mutate)")
        return 2
    for m in modules:
        p = ROOT / m
        if not (m.startswith("antenna_drake/") and m.endswith(".py") and p.is_file()):
            print(f"mutation: MUTATE: {m!r} is not a module of antenna_drake/ (a path such as "
                  f"antenna_drake/control/wind.py)")
            return 2
    tests = _split(a.tests) or _default_tests(modules)
    for t in tests:
        if not (ROOT / t).exists():
            print(f"mutation: TESTS: {t!r} does not exist")
            return 2
    if a.keep and Path(a.keep).exists():
        print(f"mutation: --keep: {a.keep} exists; give a new folder")
        return 2
    scratch = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="antenna-drake-mutation-"))
    scratch.mkdir(parents=True, exist_ok=True)
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True).stdout
    for rel in files.decode().split("\0"):
        if rel and (ROOT / rel).is_file():
            dst = scratch / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, dst)
    # mutmut reads [tool.mutmut] of pyproject.toml first, else setup.cfg: the scratch copy's pyproject has none.
    lines = ["[mutmut]", "source_paths=antenna_drake/", "only_mutate=" + "\n    ".join(modules),
             "pytest_add_cli_args_test_selection=" + "\n    ".join(tests),
             "pytest_add_cli_args=-p\n    no:cacheprovider\n    -q", ""]
    (scratch / "setup.cfg").write_text("\n".join(lines))
    env = {**os.environ, "MPLBACKEND": "Agg", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    mutmut = [sys.executable, "-m", "mutmut"]
    print(f"mutation: {', '.join(modules)} against {' '.join(tests)} in {scratch}", flush=True)
    with open(scratch / "mutmut-run.log", "wb") as log:
        r = subprocess.run([*mutmut, "run", "--max-children", str(max(1, a.max_children))], cwd=scratch, env=env,
                           stdout=log, stderr=subprocess.STDOUT)
    res = subprocess.run([*mutmut, "results", "--all", "true"], cwd=scratch, env=env, capture_output=True, text=True)
    if r.returncode != 0 and not res.stdout.strip():
        print(f"mutation: mutmut failed (exit {r.returncode}); see {scratch / 'mutmut-run.log'}")
        return 1
    per: dict[str, dict[str, int]] = {}
    survivors = []
    for line in res.stdout.splitlines():
        m = re.match(r"\s*(\S+): (.+)$", line)
        if not m:
            continue
        name, status = m[1], m[2].strip()
        mm = re.match(r"^(.*?)\.x(?:_|ǁ)", name)
        module = mm[1] if mm else name.rsplit(".", 1)[0]
        d = per.setdefault(module, {"killed": 0, "survived": 0, "other": 0})
        if status in KILLED:
            d["killed"] += 1
        elif status in SURVIVED:
            d["survived"] += 1
            survivors.append(name)
        else:
            d["other"] += 1
    with open(scratch / "survivors.diff", "w") as f:
        for name in survivors:
            f.write(subprocess.run([*mutmut, "show", name], cwd=scratch, env=env, capture_output=True,
                                   text=True).stdout + "\n")
    total_k = sum(d["killed"] for d in per.values())
    total_s = sum(d["survived"] for d in per.values())
    print(f"{'module':60s} {'killed':>7s} {'survived':>8s} {'score':>6s}")
    for module, d in sorted(per.items()):
        n = d["killed"] + d["survived"]
        print(f"{module:60s} {d['killed']:7d} {d['survived']:8d} {100 * d['killed'] / n if n else 0:5.1f}%")
    n = total_k + total_s
    score = 100 * total_k / n if n else 0.0
    print(f"{'total':60s} {total_k:7d} {total_s:8d} {score:5.1f}%")
    summary = {"modules": modules, "tests": tests, "killed": total_k, "survived": total_s, "score_percent": score,
               "per_module": per, "survivors_diff": str(scratch / "survivors.diff")}
    (scratch / "mutation_summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    print(f"mutation: survivors' diffs in {scratch / 'survivors.diff'}; summary in "
          f"{scratch / 'mutation_summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
