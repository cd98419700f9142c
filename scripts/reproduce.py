#!/usr/bin/env python3
"""Writes the generated tables of docs/reproduction.md from two sweeps of the paper scenes.

    scripts/reproduce.py --page docs/reproduction.md --command "..." DIR_A DIR_B

DIR_A and DIR_B are `grainreel sweep` folders of examples/paper/fig1a.toml and fig1b.toml
(scripts/reproduce.sh makes them). Each table goes between the page's markers
`<!-- generated:NAME -->` and `<!-- /generated:NAME -->`; the prose around them is kept. A
marker missing from the page is an error, so the page and the generator cannot drift apart.
Only the standard library: it runs wherever the build does.
"""
import argparse
import csv
import math
import re
import statistics
import sys
from pathlib import Path

# |V_z - omega r| below this is sticking: 1 % of #371's speed at 0.05 s (g t = 0.5 m/s), the
# threshold the reproduction of Fig. 2 is judged by.
STICK_TOLERANCE = 0.01  # m/s
STICK_AFTER = 0.04      # s: the paper's sticking comes after the free fall, from about 0.05 s
SPIN_TIME = 0.085       # s: after the arch, where the page compares the spins (Fig. 3)
SPIN_PARTICLES = [371, 390, 409, 428]  # the paper's line of Fig. 1(c)
K_RISE_HEIGHT = 0.03    # m above the pile's bottom: the height up to which K(z) falls in Fig. 5(a)


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return math.nan
    return v


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    if isinstance(v, str):
        return v
    if v != 0 and (abs(v) < 1e-3 or abs(v) >= 1e5):
        mantissa, exponent = f"{v:.{digits - 1}e}".split("e")
        return f"{mantissa} × 10^{int(exponent)}"
    return f"{v:.{digits}g}"


def omega(v):
    """A spin in whole rad/s with its sign."""
    return "–" if not math.isfinite(v) else f"{v:+.0f}".replace("-", "−")


def spread(values, digits=3):
    """median (min–max) of the finite values, or – when there are none."""
    v = sorted(x for x in values if isinstance(x, float) and math.isfinite(x))
    if not v:
        return "–"
    if len(v) == 1:
        return fmt(v[0], digits)
    return f"{fmt(statistics.median(v), digits)} ({fmt(v[0], digits)}–{fmt(v[-1], digits)})"


def sticking(series):
    """The longest stretch after STICK_AFTER with |V_z - omega r| < STICK_TOLERANCE, and the
    smallest |V_z - omega r| after STICK_AFTER."""
    best, start, last, smallest = None, None, None, math.inf
    for row in series:
        t = num(row["t"])
        if t < STICK_AFTER:
            continue
        slip = abs(num(row["p371_vz"]) - num(row["p371_omega_r"]))
        smallest = min(smallest, slip)
        if slip < STICK_TOLERANCE:
            start = t if start is None else start
            last = t
            if best is None or last - start > best[1] - best[0]:
                best = (start, last)
        else:
            start = None
    return best, smallest


def spins(series):
    row = min(series, key=lambda r: abs(num(r["t"]) - SPIN_TIME)) if series else None
    if row is None:
        return "–", []
    values = [num(row.get(f"p{p}_omega", "")) for p in SPIN_PARTICLES]
    return " ".join("+" if v > 0 else "−" if v < 0 else "0" for v in values), values


def peak_collisions(series):
    best = (math.nan, math.nan)
    for row in series:
        for p in SPIN_PARTICLES:
            v = num(row.get(f"p{p}_collisions", ""))
            if math.isfinite(v) and not (v <= best[0]):
                best = (v, num(row["t"]))
    return best


def profiles(rows):
    """time -> [(z_low, value)] of side "all", bottom first."""
    out = {}
    for r in rows:
        if r["side"] != "all":
            continue
        out.setdefault(num(r["t"]), []).append((num(r["z_low"]), num(r["value"]), int(r["count"] or 0)))
    for t in out:
        out[t].sort()
    return out


def kinetic_features(bins):
    """K of the lowest bin and of the bin K_RISE_HEIGHT above it (bins with particles only)."""
    full = [b for b in bins if b[2] > 0]
    if not full:
        return math.nan, math.nan
    bottom = full[0][0]
    above = min(full, key=lambda b: abs(b[0] - bottom - K_RISE_HEIGHT))
    return full[0][1], above[1]


class Scene:
    def __init__(self, folder, letter):
        self.letter = letter
        self.folder = Path(folder)
        self.rows = sorted(read_rows(self.folder / "sweep.csv"), key=lambda r: int(r["seed"]))
        self.cracks = f"fig1{letter}_cracks"

    def run_dir(self, row):
        return self.folder / "runs" / row["run"]

    def series(self, row, figure):
        path = self.run_dir(row) / f"{figure}{self.letter}.csv"
        return read_rows(path) if path.exists() else []

    def profile(self, row, figure):
        path = self.run_dir(row) / f"{figure}{self.letter}.csv"
        return profiles(read_rows(path)) if path.exists() else {}


def seed_table(scene):
    c = scene.cracks
    lines = [
        "| seed | collisions | momentum / free fall | first arch (s) | #371 sticks (s) | ω signs #371, #390, #409, #428 at 0.085 s | largest N_c of the four (per ms, at s) | largest bottleneck (d) | lowest φ | class seen | first band (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in scene.rows:
        stick, smallest = sticking(scene.series(row, "fig2"))
        stick_text = f"{stick[0]:.4f}–{stick[1]:.4f}" if stick else f"never (min slip {fmt(smallest, 2)} m/s)"
        signs, values = spins(scene.series(row, "fig3"))
        peak, at = peak_collisions(scene.series(row, "fig4"))
        kinds = [k for k in ("open", "diffuse") if row.get(f"{c}_{k}") == "1"]
        lines.append(
            f"| {row['seed']} | {fmt(num(row.get('collisions')))} | {fmt(num(row.get('momentum_over_free_fall')))} "
            f"| {fmt(num(row.get(c + '_first_arch_t')))} | {stick_text} "
            f"| {signs} ({', '.join(omega(v) for v in values)}) | {fmt(peak)} at {fmt(at)} "
            f"| {fmt(num(row.get(c + '_max_bottleneck_d')))} | {fmt(num(row.get(c + '_min_phi')))} "
            f"| {', '.join(kinds) if kinds else 'none'} | {fmt(num(row.get(c + '_first_crack_t')))} |")
    return "\n".join(lines)


def summary_table(a, b):
    def column(scene, key):
        return [num(r.get(key)) for r in scene.rows]

    def count(scene, key):
        return f"{sum(r.get(key) == '1' for r in scene.rows)} of {len(scene.rows)}"

    lines = ["| measure, median (min–max) over the seeds | (a) | (b) |", "| --- | --- | --- |"]
    rows = [
        ("relaxation t_r (s)", lambda s: spread(column(s, "relax_duration"))),
        ("collisions after t = 0", lambda s: spread(column(s, "collisions"))),
        ("collisions made elastic by the TC model (%)",
         lambda s: spread([100.0 * t / c if c > 0 else math.nan
                           for t, c in zip(column(s, "tc_collisions"), column(s, "collisions"))])),
        ("momentum at the end / free fall's", lambda s: spread(column(s, "momentum_over_free_fall"))),
        ("first dynamic arch (s)", lambda s: spread(column(s, s.cracks + "_first_arch_t"))),
        ("cracks open in every 2 d column (window detector)", lambda s: spread(column(s, s.cracks + "_cracks"))),
        ("largest bottleneck opening (d)", lambda s: spread(column(s, s.cracks + "_max_bottleneck_d"))),
        ("lowest φ between dense parts", lambda s: spread(column(s, s.cracks + "_min_phi"))),
        ("runs with an open band (g ≥ 0.5 d)", lambda s: count(s, s.cracks + "_open")),
        ("runs with a diffuse band (φ < 0.4, bridged)", lambda s: count(s, s.cracks + "_diffuse")),
        ("first band of either class (s)", lambda s: spread(column(s, s.cracks + "_first_crack_t"))),
    ]
    for label, f in rows:
        lines.append(f"| {label} | {f(a)} | {f(b)} |")
    return "\n".join(lines)


def profile_table(scenes):
    lines = [
        "| scene | t (s) | K, lowest 2 mm (m²/s²) | K, 30 mm above the bottom | seeds with K falling upwards | peak pp(z, t) (kg m/s per layer) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for scene in scenes:
        ks = [scene.profile(r, "fig5") for r in scene.rows]
        pps = [scene.profile(r, "fig6") for r in scene.rows]
        times = sorted({t for p in ks + pps for t in p})
        for t in times:
            bottom, above = zip(*[kinetic_features(p[t]) if t in p else (math.nan, math.nan) for p in ks])
            falling = sum(1 for x, y in zip(bottom, above) if math.isfinite(x) and math.isfinite(y) and x > y)
            known = sum(1 for x, y in zip(bottom, above) if math.isfinite(x) and math.isfinite(y))
            peak = [max((b[1] for b in p[t]), default=math.nan) if t in p else math.nan for p in pps]
            lines.append(f"| ({scene.letter}) | {fmt(t)} | {spread(list(bottom))} | {spread(list(above))} "
                         f"| {falling if known else '–'}{f' of {known}' if known else ''} | {spread(peak)} |")
    return "\n".join(lines)


def replace_block(page, name, body):
    pattern = re.compile(rf"(<!-- generated:{name} -->\n).*?(<!-- /generated:{name} -->)", re.S)
    if not pattern.search(page):
        sys.exit(f"reproduce.py: the page has no markers <!-- generated:{name} --> ... <!-- /generated:{name} -->")
    return pattern.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(2), page, count=1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--page", required=True, help="the Markdown page to fill (docs/reproduction.md)")
    parser.add_argument("--command", default="scripts/reproduce.sh", help="the command line the tables came from")
    parser.add_argument("--version", default="", help="grainreel --version of the build")
    parser.add_argument("scene_a", help="sweep folder of examples/paper/fig1a.toml")
    parser.add_argument("scene_b", help="sweep folder of examples/paper/fig1b.toml")
    args = parser.parse_args()
    a, b = Scene(args.scene_a, "a"), Scene(args.scene_b, "b")
    seeds = ", ".join(r["seed"] for r in b.rows)
    page = Path(args.page).read_text()
    provenance = f"Generated by `{args.command}`" + (f" with {args.version}" if args.version else "") + f", seeds {seeds}."
    page = replace_block(page, "provenance", provenance)
    page = replace_block(page, "summary", summary_table(a, b))
    page = replace_block(page, "seeds-a", seed_table(a))
    page = replace_block(page, "seeds-b", seed_table(b))
    page = replace_block(page, "profiles", profile_table([a, b]))
    Path(args.page).write_text(page)


if __name__ == "__main__":
    main()
