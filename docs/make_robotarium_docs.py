"""Regenerate docs/robotarium.md's tables and animations (issue 19).

    python docs/make_robotarium_docs.py

Runs each experiment in the Robotarium's simulator (``distswarm.robotarium``), measures
its claims beside distswarm's ideal simulation of the same scenario
(``distswarm.robotarium.claims.table``), animates it, and writes ``docs/robotarium.md``
from the template below with the tables filled in (nothing typed by hand).
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent

TEMPLATE = """# On the Robotarium

The Robotarium is Georgia Tech's remotely accessible testbed of GRITSbots:
differential-drive robots 0.11 m across on a 3.2 m × 2 m arena, at most 0.2 m/s.
Its Python simulator (`robotarium-python-simulator`, module `rps`; the extra
`distswarm[robotarium]`) runs headless in process:

```bash
distswarm robotarium run aggregation [--n 10 --r 0.3 --s-over-r 1.5 --gain 1 ...] --out DIR
distswarm robotarium run leader-follower --mode stubborn|mixed|feedback --waypoints "0,0;-0.5,0;-0.5,-0.3"
distswarm robotarium run avoidance [--n 6 --radius 0.7 --speed 0.1 --R-pz 0.2 --policy ...]
distswarm robotarium run localization [--n 8 --steps 50 --bump-distance 0.25 --start unknown ...]
distswarm robotarium export SYSTEM [options] --out DIR    # a testbed submission: DIR/main.py
```

`run` drives the simulator through its own API (`get_poses`, `set_velocities`,
`step`, the error counts `call_at_scripts_end` prints) and records the run as a
distswarm file (`run.nc`: `load`, `plot`, `check`, `animate` and `view` read it),
with the configuration, the scaling to the arena and the simulator's error
counts in its parameters, and `claims.json`. `export` writes `main.py`,
`experiment.json` and a `distswarm/` folder holding exactly the modules the
experiment imports, copied from this installation (the law and the loop `run`
uses, never a second copy): they import NumPy, SciPy and `rps` only, and a test runs
`main.py` in a fresh virtual environment with only NumPy, SciPy, matplotlib,
cvxopt and `rps`, and finds it ends where `run` ends, to the bit.

## How the laws meet the robots

- **Aggregation and leader-follower** (single integrators in the thesis): the
  law acts on the point `projection` (0.05 m) ahead of each robot, from the
  relative positions of the robots within s (what §4.2.1 lets it sense), in the
  law's time τ = gain · t (`--gain`, 1/s); the simulator's si-to-uni mapping
  turns it into (v, ω).
- **Avoidance** (unicycles in the thesis): the evader's heading law of §3.2
  drives each robot directly, at constant speed; ω is bounded so that both
  wheels stay within their limit at that speed.
- **Self-localization** (Ch. 6): the ten cells of §6.3.1 make a ring about the
  arena's centre (middle radius 0.6 m, 0.5 m wide), cell j spanning 2π w_j / Σw.
  Each step of the chain (eq. 6.4: stay with probability ε / w_j, else move one
  cell on) lasts `step_iterations` (360, 11.9 s): every robot draws its next cell
  and a point uniform in its area, and drives there (si-to-uni mapping, the
  barrier certificate on). At the step's end each robot's bump sensor reads 1
  when another robot's centre is within `bump_distance` (0.25 m, beyond the
  0.11 m at which they would collide: the barrier keeps them from touching),
  and its own filter (eq. 6.8, the model with N = n, the cells' areas in m² and
  A = π · bump_distance²) takes that reading and nothing else. The drive uses the
  robot's pose, only to realize the chain. The file is robot 0's localization
  run, with every robot's cells, positions, bumps and beliefs beside it.
- **Limits by design**: every robot's (v, ω) is scaled by one factor into the
  wheels' limit (|v| + (l/2)|ω| ≤ 0.99 · 0.2 m/s) and the simulator's clip on ω,
  so the direction of the input is kept (`distswarm.robotarium.arena.saturate`;
  the run file says how often and by how little). `--barrier` adds the
  simulator's unicycle barrier certificate, saturated again, and the run file
  reports how many inputs it changed and by how much. Starts are lattices (or a
  circle) that fit the arena; a leader's path is checked against the arena; the
  run must fit the testbed's 10 minutes. Bad input is refused before the run,
  naming the value and the limit; a leader's reference may not be faster than a
  point 0.05 m ahead can be followed at any heading within the wheels' limit
  (0.137 m/s; a feedback leader up to s/(s − r) times its reference). A pose or
  an input that is not finite stops the run (the simulator's checks are
  comparisons, which NaN passes). The simulator validates before it moves the
  robots, so the last recorded pose is not validated by it.

## Claims on the Robotarium beside the ideal simulation

Each row: the claim measured on the simulator's run | the same claim on
distswarm's own simulation of the same scenario (the law without the robots:
`simulate` in discrete time from the points the law steered at the start, with
the robots' step in τ; for avoidance, `simulate_unicycles` with the same
controllers; for localization, `simulate_microscopic` on the unrolled ring, the
robots re-placed uniformly in their cells each step, with every robot's bumps
and filter). Each claim names what would make it fail; `tests/test_robotarium.py`
makes each one fail by the mutation it is there to catch.

{tables}

What the robots change:

- the centroid of the points the law steers, fixed by the law (eq. 4.7), drifts
  by a fraction of a millimetre (the unicycles' lag, the saturation); the
  centroid of the robots' centres moves by up to 2 cm as they turn, the steered
  points being 0.05 m ahead of them (the claims measure the steered points);
- the stubborn leader's steered point stays within millimetres of its
  reference, and the mixed leader's centroid law (5.3) holds to a millimetre:
  the unicycles track what the law asks at these speeds;
- avoidance keeps R_pz and never turns into B_ep from outside, on the robots and
  in the ideal run alike; but at about 4 % of the steps a robot's heading begins
  inside B_ep (the boundary moved onto a heading that lags it), in both: the
  thesis' assumption φe ∉ B_ep (§3.2.3) does not hold under its own
  proportional law, robots or not (the reading notes say so).
- self-localization: the robots' filters beat their priors alone, on the
  robots (PMAP right at 28 % of the steps, the prior alone at 23 %, chance 10 %)
  and in the ideal run (31 % against 27 %): a small gain in one run of 50 steps.
  The robots reach the cell the chain gave them at 92 % of step ends (the rest
  are held up by the barrier or still driving). The mean-field bump rate
  (eqs. 6.1-6.2, 0.63) is well above what the robots see (0.46), and a little
  above the ideal run's (0.60, within 3 s.e.). Two effects lower it that the
  model leaves out: A = π d² takes the whole disc, but a band of width h keeps,
  on average, π d² − (4/3) d³ / h of it (79 % at d = h / 2, the largest d the
  check allows), and on the robots the barrier certificate holds them apart.
  The s.e. takes the steps as independent; the robots linger in the narrow
  cells, so one run's rate varies more than that.

## Animations

{animations}
"""

RUNS = {
    "aggregation": ("RobotariumAggregationParams", {}),
    "leader-stubborn": ("RobotariumLeaderParams", {"mode": "stubborn"}),
    "leader-mixed": ("RobotariumLeaderParams", {"mode": "mixed"}),
    "leader-feedback": ("RobotariumLeaderParams", {"mode": "feedback"}),
    "avoidance": ("RobotariumAvoidanceParams", {}),
    "localization": ("RobotariumLocalizationParams", {}),
}


def _cell(v) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k} {x}" for k, x in v.items())
    return "" if v is None else str(v)


def main() -> None:
    import distswarm.params as params
    from distswarm.robotarium import run_robotarium
    from distswarm.robotarium.claims import table
    from distswarm.viz.animate import animate

    out = HERE / "robotarium"
    out.mkdir(exist_ok=True)
    tables, gifs = [], []
    for name, (cls, kw) in RUNS.items():
        p = getattr(params, cls)(**kw)
        res = run_robotarium(p, seed=0)
        shown = ", ".join(f"{k} = {v}" for k, v in p.to_dict().items())
        rows = [
            f"### {name}\n\n`{shown}`\n",
            "| claim | on the Robotarium | | ideal simulation | |",
            "| --- | --- | --- | --- | --- |",
        ]
        for r in table(res):
            ideal = "" if r["ideal_holds"] is None else ("holds" if r["ideal_holds"] else "FAILS")
            rows.append(
                f"| {r['claim']} | {_cell(r['value'])} | {'holds' if r['holds'] else 'FAILS'} "
                f"| {_cell(r['ideal'])} | {ideal} |"
            )
        tables.append("\n".join(rows))
        animate(res, out / f"{name}.gif", max_frames=40, dpi=50, fps=8)
        gifs.append(f"![{name}](robotarium/{name}.gif)")
        print("done", name, flush=True)
    text = TEMPLATE.format(tables="\n\n".join(tables), animations=" ".join(gifs))
    (HERE / "robotarium.md").write_text(text)


if __name__ == "__main__":
    main()
