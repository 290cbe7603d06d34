"""docs/results.md's speed sections: make train on a fresh clone, the dataset factory, one FE case,
the FE's profile, and the factory against an earlier commit's (benchmarks/speedup.py)."""

from __future__ import annotations

from ._tables import ms, pct, table

__all__ = ["fresh_train", "generate", "dataset", "fe", "profile", "speedup"]


def generate(d: dict) -> str:
    rows = [
        ["1", f"{d['rows_per_s_1']:.1f}", f"{d['traces_per_s_1']:.1f}", ""],
        [str(d["jobs"]), f"{d['rows_per_s_n']:.1f}", f"{d['traces_per_s_n']:.1f}", pct(d["parallel_efficiency"])],
    ]
    return "\n".join(
        [
            f"The `{d['experiment']}` plan, {d['cases']} cases x {d['forces_per_case']} forces, every trace probed up "
            f"to {d['probe_ceiling_n']:g} N, on a local process pool:",
            "",
            table(["workers", "rows/s", "traces/s", "parallel efficiency"], rows),
            "",
            f"Capacity measured for {pct(d['exact_capacity_share_inside'])} of the cases whose capacity lies under "
            f"the ceiling ({pct(d['exact_capacity_share_all'])} of all); failed rows {pct(d['failed_rows'])}.",
        ]
    )


def fe(d: dict) -> str:
    rows = [
        [
            name,
            ms(m["median_ms"]),
            f"{m['min_ms']:.1f}-{m['max_ms']:.0f}",
            ms(m["mean_ms"]),
            f"{m['evaluations_median']:.0f}",
            pct(m["failed"]),
        ]
        for name, m in d["models"].items()
    ]
    return "\n".join(
        [
            f"`simulate_grasp`, one force, no probe, {d['n']} Sobol cases over the dataset's box (seed {d['seed']}):",
            "",
            table(["frame", "median", "min-max", "mean", "Newton evaluations", "failed"], rows),
            "",
            f"To compare machines by: `solve_frame` on a 50-element cantilever took {d['cantilever_median_ms']:.2f} ms "
            "in the same run (these cores are shared, and their speed moves from day to day).",
        ]
    )


def profile(d: dict) -> str:
    rows = [[f"`{r['function']}`", pct(r["share"]), f"{r['us_per_call']:.0f} us", r["calls"]] for r in d["top"][:8]]
    evals = sorted(d["evaluations"])
    return "\n".join(
        [
            f"{d['cases']} cases x {d['forces_per_case']} forces with the probe, under cProfile; Newton evaluations "
            f"a trace: median {evals[len(evals) // 2]}:",
            "",
            table(["function", "share of the time", "per call", "calls"], rows),
        ]
    )


def fresh_train(d: dict) -> str:
    runs = [d] + ([d["against"]] if "against" in d else [])
    header = ["part"] + [f"`{r['commit'][:7]}`" for r in runs] if len(runs) > 1 else ["part", "wall time"]
    parts = list(dict.fromkeys(step for r in runs for step in r["steps_s"]))
    rows = [[step] + [f"{r['steps_s'][step]:.0f} s" if step in r["steps_s"] else "" for r in runs] for step in parts]
    rows.append(["in all"] + [f"{r['total_s'] / 60:.1f} min" for r in runs])
    against = (
        f" Just before it, in the same way (one after the other, not in turn: the cores' speed moves within the "
        f"hour), the base commit `{d['against']['commit'][:7]}`'s own `make train` took "
        f"{d['against']['total_s'] / 60:.1f} min: this code takes x{d['total_s'] / d['against']['total_s']:.2f} of it."
        if len(runs) > 1
        else ""
    )
    return "\n".join(
        [
            f"A clean clone on {d['machine_cores']} cores, `make train` end to end (the environment installed, the "
            f"dataset built, the surrogate trained): {d['total_s'] / 60:.1f} min.{against}",
            "",
            table(header, rows),
        ]
    )


def dataset(m: dict) -> str:
    counts = ", ".join(f"{k} {v}" for k, v in m["counts"].items())
    return f"{m['n_cases']} cases, {m['n_rows']} rows in {m['n_chunks']} chunks; rows by status: {counts}."


def speedup(d: dict) -> str:
    fe, gen, yardstick = d["fe"], d["generate"], d["cantilever_ms"]
    rows = [
        [
            f"base `{d['base'].split()[0]}`" if name == "base" else "this code",
            ms(fe[name]["median_ms"]),
            ms(fe[name]["mean_ms"]),
            pct(fe[name]["failed"]),
            f"{gen[name]['rows_per_s']:.1f}",
            f"{gen[name]['cases_per_s']:.1f}",
            f"{gen[name]['rows_per_case']:g}",
            f"{yardstick[name]:.2f} ms",
        ]
        for name in ("base", "head")
    ]
    ratio = {k: fe["head"][k] / fe["base"][k] for k in ("median_ms", "mean_ms")}
    rows_ratio = gen["head"]["rows_per_s"] / gen["base"]["rows_per_s"]
    header = ["code", "FE case median", "mean", "failed", "dataset rows/s", "cases/s", "rows a case", "cantilever"]
    return "\n".join(
        [
            f"The same cores in one run, against the base commit `{d['base'].split()[0]}`: `simulate_grasp` at one "
            f"force on "
            f"{d['cases']} Sobol cases over this code's dataset box, the two trees taking each case in turn "
            f"({d['passes']} passes); each tree's own dataset factory on 2 workers, {d['gen_cases']} cases a run, "
            f"{d['rounds']} runs in turn:",
            "",
            table(header, rows),
            "",
            f"This code against the base: the FE case's median x{ratio['median_ms']:.2f} and mean "
            f"x{ratio['mean_ms']:.2f}, the dataset's rows/s x{rows_ratio:.1f}. The cantilever's code changed too, so "
            "it gauges the machine only against the same tree's figure in another run.",
        ]
    )
