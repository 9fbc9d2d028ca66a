"""The docs' quoted figures are the results files they name: docs/performance.md's env speed table
(`results/performance.json`) and physics floor (`results/physics_floor.json`), docs/reliability.md's kill
figures (`results/kill_resume.json`). A results file regenerated without its doc, or a doc edited by hand,
fails here. (README's figures are generated blocks, checked by `pipeline.headline --check`.)"""

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _doc(name: str) -> str:
    return (ROOT / "docs" / name).read_text()


def _number(text: str) -> float:
    return float(text.replace(",", "").strip())


def test_the_env_speed_table_is_performance_json():
    ids = json.loads((ROOT / "results" / "performance.json").read_text())["envs"]["ids"]
    rows = re.findall(r"^\| (AmphibianHunt\w*-v2) \| ([\d,]+) \| ([\d.]+) \| ([\d,]+) \| ([\d.]+) \|$", _doc(
        "performance.md"), re.M)
    assert {r[0] for r in rows} == {i for i in ids if i.endswith("-v2")}  # every v2 id, once
    for env_id, single, single_ratio, vector, vector_ratio in rows:
        r = ids[env_id]
        assert _number(single) == round(r["single_steps_per_s"]) and _number(vector) == round(r["vector_steps_per_s"])
        for quoted, value in ((single_ratio, r["single_ratio"]), (vector_ratio, r["vector_ratio"])):
            digits = len(quoted.split(".")[1])
            assert _number(quoted) == round(value, digits), (env_id, quoted, value)


def test_the_floor_table_is_physics_floor_json():
    rows = json.loads((ROOT / "results" / "physics_floor.json").read_text())["rows"]
    doc = _doc("performance.md")
    for r in rows:
        tol = f"{r['tol_m']:.0e}".replace("e-0", "e-") if r["tol_m"] else None  # 5e-05 is written 5e-5
        name = f"ROS34PW2, tol {tol} m" if r["method"] == "rosw" else f"RK4 x {r['substeps']}"
        line = next((x for x in doc.splitlines() if x.startswith(f"| {name}") or x.startswith(f"| **{name}")), None)
        assert line is not None, name
        cells = [c.strip().strip("*") for c in line.strip("|").split("|")]
        quoted = cells[1].split()[0]
        digits = len(quoted.split(".")[1]) if "." in quoted else 0
        assert round(1e3 * r["worst_tip_error_m"], digits) == float(quoted), (name, cells[1])
        assert _number(cells[2]) == round(r["evaluations"], 1) and _number(cells[4]) == round(r["us_per_state"], 1)


def test_the_kill_figures_are_kill_resume_json():
    r = json.loads((ROOT / "results" / "kill_resume.json").read_text())
    doc = " ".join(_doc("reliability.md").split())  # the prose's line breaks as spaces
    assert f"{r['kills']} kills survived of {r['kills']} tried, {r['inside_a_write']}" in doc and r["survived"]
    assert f"finished its {r['final_steps']:,} steps" in doc and f"has {r['curve_points']} points" in doc
    assert f"widest gap {r['widest_gap']} env steps" in doc


def test_the_evaluation_kill_figures_are_kill_evaluate_json():
    r = json.loads((ROOT / "results" / "kill_evaluate.json").read_text())
    doc = " ".join(_doc("reliability.md").split())
    assert (f"{r['kills']} kills, {r['killed_before_the_end']} of them before the run's end, "
            f"{r['left_a_staging_folder']} of them leaving a staging folder; after recover "
            f"{r['old_set_after_recover']} rounds held the old set and {r['new_set_after_recover']} the new, "
            f"{r['mixed']} a mix") in doc


def _soak_sections() -> tuple[str, str]:
    """docs/reliability.md's soak section before its long soak, and the long soak's."""
    doc = _doc("reliability.md")
    soak = doc[doc.index("## Soak"):doc.index("## Kills")]
    return soak.split("### The long soak")[0], soak.split("### The long soak")[1]


def test_the_soak_table_is_soak_json():
    cases = json.loads((ROOT / "results" / "soak.json").read_text())["cases"]
    rows = re.findall(r"^\| (\w+) \| (random|bang) \| ([\d,]+) \| ([\d,]+) \| ([\d.]+) MB \| ([\d.]+) % \|",
                      _soak_sections()[0], re.M)
    assert len(rows) == len(cases)
    for (tier, policy, steps, episodes, rss, growth), c in zip(rows, cases, strict=True):
        assert (tier, policy) == (c["tier"], c["policy"]) and c["finite"]
        assert _number(steps) == c["env_steps"] and _number(episodes) == c["episodes"]
        assert float(rss) == round(c["rss_after_warmup_mb"], 1) and float(growth) == round(100 * c["rss_growth"], 2)


def test_the_stall_figures_are_stall_rate_json():
    rows = json.loads((ROOT / "results" / "stall_rate.json").read_text())["rows"]
    doc = " ".join(_doc("performance.md").split())
    rnd = [r["fallbacks_per_1000_env_steps"] for r in rows if r["agent"] == "random" and r["fallbacks"]]
    best = [r["fallbacks_per_1000_env_steps"] for r in rows if r["agent"] != "random" and r["fallbacks"]]
    assert f"{min(rnd):.3f}-{max(rnd):.3f} times per 1000 env steps under random torques" in doc
    assert f"and {min(best):.3f}-{max(best):.3f} under the best classical hunter" in doc
    by = {r["tier"]: r for r in rows if r["agent"] != "random"}
    leaves, canopy = by["leaves"], by["canopy"]
    assert (f"leaves ({leaves['fallbacks']} intervals in {leaves['episodes_with_a_fallback']} of "
            f"{leaves['episodes']} episodes: {leaves['evaluations_per_env_step']:.1f} evaluations") in doc
    assert f"canopy ({canopy['fallbacks']} in {canopy['episodes_with_a_fallback']}: " \
           f"{canopy['evaluations_per_env_step']:.1f})" in doc


def test_the_long_soak_is_every_case_whole_finite_flat_and_steady_and_its_table():
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import soak

    long = json.loads((ROOT / "results" / "soak_long.json").read_text())
    assert long["steps_per_case"] == 10**7
    cases = long["cases"]
    assert sorted((c["tier"], c["policy"]) for c in cases) == sorted(
        (t, p) for t in soak.TIERS for p in soak.POLICIES)  # every tier under both policies
    for c in cases:
        assert c["finite"] and c["env_steps"] >= 10**7 and c["protocol"] == soak.PROTOCOL
        assert c["rss_growth"] < 0.01 and c["steady"] is True
        assert len(c["cpu_us_per_step_by_tenth"]) == 10 == len(c["rss_mb_by_tenth"])
    rows = re.findall(r"^\| (\w+) \| (random|bang) \| ([\d,]+) \| ([\d,]+) \| ([\d.]+) MB \| ([\d.]+) % \| "
                      r"([\d.]+) µs \| ([\d.]+) µs \| ([\d.]+) µs \| (yes|no) \|", _soak_sections()[1], re.M)
    assert len(rows) == len(cases)
    for (tier, policy, steps, episodes, rss, growth, first, last, dearest, steady), c in zip(rows, cases, strict=True):
        us = c["cpu_us_per_step_by_tenth"]
        assert (tier, policy, _number(steps), _number(episodes)) == (c["tier"], c["policy"], c["env_steps"],
                                                                      c["episodes"])
        assert (float(rss), float(growth)) == (round(c["rss_after_warmup_mb"], 1), round(100 * c["rss_growth"], 2))
        assert (float(first), float(last), float(dearest)) == (round(us[0], 1), round(us[-1], 1),
                                                               round(max(us[:-1]), 1))
        assert (steady == "yes") == c["steady"]


def _make_run_line() -> str:
    """README's `make run` sentence as `benchmarks/make_run_seeds.py`'s results file gives it: the first seed
    evaluated every row (a fresh clone's first `make run`), the later ones took the references' from the cache."""
    r = json.loads((ROOT / "results" / "make_run.json").read_text())
    seeds = r["seeds"]

    def span(values, fmt):
        lo, hi = min(values), max(values)
        return fmt(lo) if fmt(lo) == fmt(hi) else f"{fmt(lo)}-{fmt(hi)}"

    def minutes(s):
        return f"{int(s // 60)} min {round(s % 60):d} s"

    first, later = seeds[0], seeds[1:]
    assert first["rows_evaluated"] == first["rows"] and all(c["rows_evaluated"] == 1 for c in later)
    walls = [c["wall_s"] for c in later]
    rates = [c["profile"]["env_steps_per_s"] for c in seeds]
    within = sum(c["within"] for c in seeds)
    return (f"`make run` took {minutes(first['wall_s'])} the first time and {minutes(min(walls))} to "
            f"{minutes(max(walls))} each time after (the servo's, random's and the reference model's rows then "
            f"come from the evaluation cache), on 2 cores over {len(seeds)} training seeds in a row "
            f"({r['machine'].split(',')[0]}, {r['date']}, `results/make_run.json`; numba's kernels already "
            f"compiled, which the very first call does in about 100 s): PPO at "
            f"{span(rates, lambda x: f'{x / 1e3:.1f}k')} env steps/s caught "
            f"{span([c['ppo_capture_rate'] for c in seeds], lambda x: f'{x:.3f}')}, the servo "
            f"{seeds[0]['servo_capture_rate']:.3f}; {within} of {len(seeds)} seeds within {r['within']} of it.")


def test_the_make_run_sentence_is_make_run_json():
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert _make_run_line() in readme
