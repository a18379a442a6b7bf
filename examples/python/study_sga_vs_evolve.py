"""Study: 6 evolutions of pygmo 2's `sga` on `OdorProblem` against 6 of
`gpuevo evolve` (preset low, the same budget: population 30, 6 runs per
individual, 400 generations, seeds 1-6). Each champion is tested on the
test scenario from 1000 random starts; prints a Markdown table of test
P(d_T <= 6 m) and I/H per evolution.

* pygmo: `common.paper_sga` (the paper's operators in pygmo 2's sga), the
  problem re-seeded by sga every generation; afterwards the final
  population (pygmo keeps no champion of a stochastic problem) is
  post-evaluated with 30 training runs
  and the lowest mean cost is tested (`gpuevo evolve` post-evaluates every
  generation's best instead). The 6 evolutions run in parallel processes,
  one CPU thread each.
* gpuevo: `gpuevo evolve --pop 30 --runs 6 --evolutions 6 --seed 1`
  (defaults: pygmo variant, best20, CRN), its results.json's test rows.

    python examples/python/study_sga_vs_evolve.py [--gen 400] [--out study] [--bin target/release/gpuevo]
"""

import argparse
import json
import multiprocessing as mp
import os
import pathlib
import shutil
import subprocess
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]


def one_sga(args):
    seed, gen, runs, pop_size, threads, cache = args
    import pygmo as pg

    from gpuevo.pygmo import OdorProblem
    from common import champion_of, paper_sga

    t0 = time.time()
    prob = pg.problem(OdorProblem(preset="low", runs=runs, seed=seed, threads=threads, cache=cache))
    pop = pg.population(prob, size=pop_size, seed=seed, b=pg.bfe())
    pop = paper_sga(gen, seed).evolve(pop)
    post, p, ih = champion_of(prob, pop, seed=seed)
    return dict(seed=seed, p=p, ih=ih, post=post, fevals=pop.problem.get_fevals(), secs=time.time() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gen", type=int, default=400)
    ap.add_argument("--evolutions", type=int, default=6)
    ap.add_argument("--out", default="study-sga-vs-evolve")
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "gpuevo"))
    ap.add_argument("--cache", default=None)
    ap.add_argument("--procs", type=int, default=os.cpu_count())
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)

    # gpuevo evolve: 6 evolutions in one batch
    run_dir = out / "evolve"
    if run_dir.exists():
        shutil.rmtree(run_dir)
    cmd = [a.bin, "evolve", "--pop", "30", "--runs", "6", "--evolutions", str(a.evolutions),
           "--generations", str(a.gen), "--seed", "1", "--backend", "cpu", "--out", str(run_dir)]
    if a.cache:
        cmd += ["--cache", a.cache]
    t0 = time.time()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    evolve_s = time.time() - t0
    res = json.loads((run_dir / "results.json").read_text())
    evo_rows = [(e["seed"], e["test_random"]["p_within_6m"], e["test_random"]["mi_norm_mean"])
                for e in res["evolutions"]]

    # pygmo sga: 6 evolutions, in parallel processes
    t0 = time.time()
    jobs = [(s, a.gen, 6, 30, 1, a.cache) for s in range(1, a.evolutions + 1)]
    ctx = mp.get_context("spawn")
    with ctx.Pool(a.procs) as pool:
        sga_rows = pool.map(one_sga, jobs)
    sga_s = time.time() - t0

    lines = [f"Preset low, pop 30, 6 runs, {a.gen} generations; test scenario, 1000 random starts per champion.",
             "", "| evolution (seed) | pygmo sga: test P(d_T <= 6 m) | pygmo sga: I/H | gpuevo evolve: test P(d_T <= 6 m) | gpuevo evolve: I/H |",
             "|---|---|---|---|---|"]
    for s, (e_seed, ep, eih) in zip(sga_rows, evo_rows):
        lines.append(f"| {s['seed']} | {s['p']:.3f} | {s['ih']:.3f} | {ep:.3f} | {eih:.3f} |")
    mean = lambda xs: float(np.mean(xs))
    lines.append(f"| **mean** | **{mean([s['p'] for s in sga_rows]):.3f}** | {mean([s['ih'] for s in sga_rows]):.3f} | "
                 f"**{mean([r[1] for r in evo_rows]):.3f}** | {mean([r[2] for r in evo_rows]):.3f} |")
    lines.append(f"| best | {max(s['p'] for s in sga_rows):.3f} | {max(s['ih'] for s in sga_rows):.3f} | "
                 f"{max(r[1] for r in evo_rows):.3f} | {max(r[2] for r in evo_rows):.3f} |")
    lines.append("")
    lines.append(f"Wall time: gpuevo evolve {evolve_s:.0f} s (6 evolutions in one batch, all cores, incl. post-evaluation and tests); "
                 f"pygmo sga {sga_s:.0f} s ({a.procs} processes x 1 thread; {sga_rows[0]['fevals']} fitness calls per evolution).")
    text = "\n".join(lines)
    (out / "study.md").write_text(text + "\n")
    (out / "study.json").write_text(json.dumps(dict(sga=sga_rows, evolve=evo_rows, evolve_s=evolve_s, sga_s=sga_s), indent=1))
    print(text)


if __name__ == "__main__":
    main()
