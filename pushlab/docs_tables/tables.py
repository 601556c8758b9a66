"""The named tables and values of the docs, each rendered from the shipped artefacts
(``policies/``), the code's constants and the committed measurements (``docs/results/``).

A renderer takes :class:`~pushlab.docs_tables.sources.Sources` and returns Markdown; a page
asks for one by name (``<!-- table: NAME -->``, ``<!-- value: NAME -->``).
"""

from __future__ import annotations

import importlib
import textwrap
from collections.abc import Callable

from pushlab.docs_tables.markdown import MAX_WIDTH, table
from pushlab.docs_tables.sources import Sources

PAPER_DIRECTIONS_DEG = (0.0, -45.0, -90.0, -135.0, 180.0)
STEP_TABLE_FILES = {"single-step": "policies/single-step.json", "double-step": "policies/double-step.json"}


def _deg(x: float) -> str:
    return f"{x:g}".replace("-", "−")


def _signed(x: float, fmt: str = "{:.2f}") -> str:
    """A number with a typographic minus, and no sign on a value that rounds to zero."""
    text = fmt.format(x)
    return (text.lstrip("-") if float(text) == 0 else text).replace("-", "−")


def _num(x: float, digits: int = 2) -> str:
    """At most ``digits`` decimals, no trailing zeros (30, 42.72, −69.44)."""
    return _signed(x, f"{{:.{digits}f}}").rstrip("0").rstrip(".")


def _vec(v: list[float] | None) -> str:
    return "-" if v is None else f"({_signed(v[0])}, {_signed(v[1])})"


def _made_with(src: Sources, *names: str) -> str:
    """The caption under a table made from results files: the command and the date."""
    parts = [f"`{src.result(n)['command']}` ({src.result(n)['measured']}, "
             f"`docs/results/{n}.json`)" for n in names]
    return caption("Made with " + "; ".join(parts) + ".")


def caption(text: str) -> str:
    """A paragraph under a table, wrapped to the table width."""
    return "\n" + textwrap.fill(text, MAX_WIDTH, break_long_words=False, break_on_hyphens=False) + "\n"


def _constant(path: str) -> object:
    module, name = path.rsplit(".", 1)
    return getattr(importlib.import_module(module), name)


CONSTANT_PREFIX = "const:"
"""A value named ``const:pushlab.module.NAME`` is that constant of the code."""


def constant_value(path: str) -> str:
    """A code constant as prose shows it (``{:g}`` for a number)."""
    value = _constant(path)
    return f"{value:g}" if isinstance(value, int | float) else str(value)


# --- Table I ------------------------------------------------------------------------------

def _table1_rows(src: Sources) -> list[dict]:
    return src.output("table1")


def _push_label(r: dict) -> str:
    return f"{r['direction']} {_deg(r['direction_deg'])}"


def table1(src: Sources) -> str:
    """Table I beside the paper: the robust max push forward, sideways and backward."""
    mass_kg = src.output("model")["total_mass_kg"]
    rows = [[_push_label(r), f"{r['paper_max_impulse_kgms']:g}", f"{r['paper_max_impulse_per_mass_mps']:.2f}",
             f"{r['robust_max_impulse_kgms']:.2f}", f"{r['robust_max_impulse_kgms'] / mass_kg:.3f}"]
            for r in _table1_rows(src)]
    bisection = " / ".join(f"{r['max_impulse_kgms']:.2f}" for r in _table1_rows(src))
    grid = _config_value("configs/table1.yaml", "grid_kgms")(src)
    return table(["push [deg]", "paper ΔP [kg m/s]", "paper ΔP/M [m/s]", "pushlab ΔP [kg m/s]",
                  "pushlab ΔP/M [m/s]"], rows, [False, True, True, True, True]) + caption(
        f"pushlab: the robust max push, every impulse on a {grid} kg m/s grid below it "
        f"recovered (the bisection's max: {bisection} kg m/s). "
        + _made_with(src, "table1").strip())


def table1_paper(src: Sources) -> str:
    """The paper's Table I, quoted, beside this model's measured row."""
    paper_rows = _constant("pushlab.search.table1.PAPER_ROWS")
    by_dir = {r["direction"]: r for r in _table1_rows(src)}
    rows = [[f"{d} ΔP [kg m/s]", *[f"{v[d]:g}" if d in v else "-" for _, _, v in paper_rows],
             f"{by_dir[d]['robust_max_impulse_kgms']:.2f}" if d in by_dir else "-"]
            for d in ("forward", "sideways", "backward")]
    legend = "; ".join(f"{ref}: {controller}" for ref, controller, _ in paper_rows)
    return table(["push", *[ref for ref, _, _ in paper_rows], "pushlab `mixed`"], rows,
                 [False, *[True] * (len(paper_rows) + 1)]) + caption(
        f"The paper's Table I, quoted ({legend}); pushlab's column from `docs/results/table1.json`.")


def table1_bounds(src: Sources) -> str:
    """Table I's pushes against the LIPM capturability bounds with 0, 1, 2 and N steps."""
    rows_in = _table1_rows(src)
    rows = [["v at push end [m/s]", *[_vec(r["com_vel_at_push_end_mps"]) for r in rows_in]],
            ["robust ΔP [kg m/s]", *[f"{r['robust_max_impulse_kgms']:.2f}" for r in rows_in]],
            *[[f"ΔP / LIPM {k}-step bound [ratio]", *[f"{r['fraction_of_bound'][k]:.2f}" for r in rows_in]]
              for k in ("0", "1", "2", "N")]]
    return table(["quantity [unit]", *[_push_label(r) + "°" for r in rows_in]], rows,
                 [False, *[True] * len(rows_in)]) + _made_with(src, "table1")


# --- compare (learned baseline) -----------------------------------------------------------

def _compare(src: Sources) -> dict:
    return src.output("compare")


def compare_maxpush(src: Sources) -> str:
    """Max push per strategy and direction (the success on the push set is in ``compare``)."""
    out = _compare(src)
    names = list(dict.fromkeys(r["strategy"] for r in out["rows"]))
    dirs = list(dict.fromkeys(r["direction_deg"] for r in out["rows"]))
    cell = {(r["strategy"], r["direction_deg"]): r for r in out["rows"]}
    rows = [[f"`{n}`", *[f"{cell[n, d]['max_impulse_kgms']:.2f}" for d in dirs]] for n in names]
    return table(["strategy", *[f"{_deg(d)}° [kg m/s]" for d in dirs]], rows,
                 [False, *[True] * len(dirs)]) + _made_with(src, "compare")


def compare(src: Sources) -> str:
    """Every row of ``pushlab compare``."""
    rows = [[f"`{r['strategy']}`", _deg(r["direction_deg"]), f"{r['max_impulse_kgms']:.2f}",
             f"{r['max_impulse_per_mass_mps']:.3f}", f"{r['robust_max_impulse_kgms']:.2f}",
             f"{100 * r['success_rate']:.0f}", str(r["failure_reason_above"])] for r in _compare(src)["rows"]]
    return table(["strategy", "dir. [deg]", "ΔP [kg m/s]", "ΔP/M [m/s]", "robust [kg m/s]", "set [%]",
                  "failure above"], rows, [False, True, True, True, True, True, False]) + caption(
        "ΔP: the bisection's max push; robust: every grid impulse below it recovers; set: the "
        "share of the fixed push set recovered; failure above: the verdict of the first failure "
        "above the max. " + _made_with(src, "compare").strip())


def push_set(src: Sources) -> str:
    return ", ".join(f"{x:g}" for x in _compare(src)["push_set_kgms"])


# --- in place -----------------------------------------------------------------------------

IN_PLACE = ("stance", "ankle", "hip")


def in_place(src: Sources) -> str:
    """The in-place strategies' max push (from ``compare``) against the LIPM 0-step bound."""
    bound = {b["direction_deg"]: b["max_impulse_kgms"] for b in src.output("limits")}
    rows = [[f"`{r['strategy']}`", _deg(r["direction_deg"]), f"{r['max_impulse_kgms']:.2f}",
             f"{r['max_impulse_per_mass_mps']:.3f}",
             f"{r['max_impulse_kgms'] / bound[r['direction_deg']]:.2f}",
             str(r["failure_reason_above"])]
            for r in _compare(src)["rows"] if r["strategy"] in IN_PLACE]
    return table(["strategy", "dir. [deg]", "ΔP [kg m/s]", "ΔP/M [m/s]", "/ LIPM bound [ratio]",
                  "first failure above"], rows,
                 [False, True, True, True, True, False]) + _made_with(src, "compare", "limits")


def limits(src: Sources) -> str:
    """The LIPM 0-step bound per direction, with the reaction's latency and without."""
    bounds = src.output("limits")
    rows = [["CoM to support edge [m]", *[f"{b['edge_distance_m']:.3f}" for b in bounds]],
            ["bound ΔP [kg m/s]", *[f"{b['max_impulse_kgms']:.2f}" for b in bounds]],
            ["bound ΔP/M [m/s]", *[f"{b['max_impulse_per_mass_mps']:.3f}" for b in bounds]],
            ["instant reaction ΔP [kg m/s]", *[f"{b['instant_impulse_kgms']:.2f}" for b in bounds]]]
    return table(["quantity [unit]", *[f"{_deg(b['direction_deg'])}°" for b in bounds]], rows,
                 [False, *[True] * len(bounds)]) + _made_with(src, "limits")


def sagittal_bound(src: Sources) -> str:
    """The in-place optimal-control bound per direction and set of free joints."""
    rows = [[_deg(r["direction_deg"]), r["joints"], f"{r['max_impulse_kgms']:.2f}",
             f"{r['max_impulse_per_mass_mps']:.3f}", f"{r['peak_flexion_deg']['hip']:.0f}",
             f"{r['peak_flexion_deg']['waist']:.0f}"] for r in src.output("sagittal_bound")]
    return table(["dir. [deg]", "joints free", "bound ΔP [kg m/s]", "ΔP/M [m/s]", "hip peak [deg]",
                  "waist peak [deg]"], rows,
                 [True, False, True, True, True, True]) + caption(
        "joints free: free from the push's end (all: ankle, knee, hip, waist); a joint that is not "
        "free follows the stance controller, so its peak is the stance's. " + _made_with(
            src, "sagittal_bound").strip())


# --- domains and step tables ----------------------------------------------------------------

def domains(src: Sources) -> str:
    """Each strategy's max push per direction, measured above the strategy before it."""
    raw = src.json("policies/domains.json")
    pts = raw["points"]
    dirs = [p["direction_deg"] for p in next(iter(pts.values()))]
    rows = [[f"`{name}`", *[f"{p['max_impulse_kgms']:.2f}" for p in points]] for name, points in pts.items()]
    return table(["strategy", *[f"{_deg(d)}° [kg m/s]" for d in dirs]], rows,
                 [False, *[True] * len(dirs)]) + caption(
        "From `policies/domains.json` (`pushlab domains`).")


def _samples(src: Sources, strategy: str) -> str:
    rel = STEP_TABLE_FILES[strategy]
    rows = [[_num(s["direction_deg"]), _num(s["impulse_kgms"]), _vec(s["com_vel_mps"]),
             _signed(s["controls_rad"][0], "{:.3f}"), _signed(s["controls_rad"][1], "{:.3f}"),
             f"{100 * s['success_fraction']:.0f}", str(s["region_cells"])]
            for s in src.json(rel)["samples"]]
    return table(["dir. [deg]", "ΔP [kg m/s]", "v [m/s]", "θs [rad]", "θl [rad]", "grid ok [%]",
                  "region [cells]"], rows, [True, True, False, True, True, True, True]) + caption(
        f"From `{rel}` ({len(rows)} samples; v: CoM velocity at push end; grid ok: share of the "
        "search grid that recovers; region: the kept 4-connected region).")


def single_step_samples(src: Sources) -> str:
    return _samples(src, "single-step")


def double_step_samples(src: Sources) -> str:
    return _samples(src, "double-step")


# --- robustness ---------------------------------------------------------------------------

_SHORT_REASON = {"pelvis_low": "low", "non_foot_contact": "contact", "wrong_step_count": "steps",
                 "not_settled": "moving", "stepped": "stepped", "sim_unstable": "unstable",
                 "error": "error"}
"""Failure reasons (:data:`pushlab.sim.outcome.FAILURE_REASONS`, and a trial's error) as
short table cells."""


def _robustness_table(rows_in: list[dict], key: Callable[[dict], tuple[float, float]]) -> str:
    variants = list(dict.fromkeys(r["model_variant"] for r in rows_in))
    cells: dict[tuple, dict[str, dict]] = {}
    for r in rows_in:
        cells.setdefault(key(r), {})[r["model_variant"]] = r
    rows = [[_num(d), _num(i), *["✓" if c[v]["recovered"] else _SHORT_REASON[c[v]["failure_reason"]]
                                 for v in variants]] for (d, i), c in cells.items()]
    rows.append(["recovered", "", *[
        f"{sum(r['recovered'] for r in rows_in if r['model_variant'] == v)}/"
        f"{sum(r['model_variant'] == v for r in rows_in)}" for v in variants]])
    return table(["dir. [deg]", "ΔP [kg m/s]", *variants], rows, [False, True, *[False] * len(variants)]) + (
        caption("✓: recovered; otherwise the failure reason: " + ", ".join(
            f"{short} {reason}" for reason, short in _SHORT_REASON.items()) + "."))


def robustness(src: Sources) -> str:
    """The single-step table's sample pushes on the changed models (paper VI)."""
    rows = src.output("robustness")
    return _robustness_table(rows, lambda r: (r["direction_deg"], r["impulse_kgms"])) + _made_with(
        src, "robustness")


def robustness_crossover(src: Sources) -> str:
    """The crossover's sideways band on the changed models."""
    return _robustness_table(src.output("robustness_crossover")["trials"],
                             lambda r: (r["direction_deg"], round(r["impulse_kgms"], 6))) + _made_with(
        src, "robustness_crossover")


# --- verification map ---------------------------------------------------------------------

def verify_mixed(src: Sources) -> str:
    """The Fig. 4 verification grid of ``mixed``: recovered pushes per domain of
    ``policies/domains.json`` (the innermost force-plane hull holding the push)."""
    import math

    import numpy as np
    from scipy.spatial import Delaunay

    from pushlab.control.domains import Domains

    found = Domains.load(src.root / "policies/domains.json")
    names = list(found.points)
    hulls = {n: Delaunay(found.hull(n, "force")) for n in names}
    counts: dict[str, list[int]] = {}
    for t in src.output("verify_mixed")["trials"]:
        a = math.radians(t["direction_deg"])
        xy = np.array([t["force_n"] * math.cos(a), t["force_n"] * math.sin(a)])
        inside = next((n for n in names if hulls[n].find_simplex(xy) >= 0), None)
        label = ("outside every hull" if inside is None else
                 f"H(`{inside}`)" if inside == names[0] else f"Ω(`{inside}`)")
        c = counts.setdefault(label, [0, 0])
        c[0] += 1
        c[1] += bool(t["recovered"])
    order = [f"H(`{names[0]}`)", *[f"Ω(`{n}`)" for n in names[1:]], "outside every hull"]
    rows = [[k, str(counts[k][0]), str(counts[k][1])] for k in order if k in counts]
    rows.append(["all", str(sum(c[0] for c in counts.values())), str(sum(c[1] for c in counts.values()))])
    return table(["domain (force plane)", "grid pushes [count]", "recovered [count]"], rows,
                 [False, True, True]) + _made_with(src, "verify_mixed")


# --- design: parameters and verdict -------------------------------------------------------

PAPER_PARAMETERS = (
    ("s", "pushlab.control.hip.HIP_SYNERGY", "", "synergy τ_hip = s τ_ankle (III-B)"),
    ("yield kp", "pushlab.control.hip.HIP_YIELD_KP_FRACTION", "× kp", "hip kp while yielding (III-B)"),
    ("β1", "pushlab.control.hip.HIP_REGAIN_S", "s", "hip kp regain time (III-B)"),
    ("ω", "pushlab.control.ankle.OMEGA_RADPS", "rad/s", "Eq. 1: kp = M ω², kd = 2 M ω (III-A)"),
    ("β2", "pushlab.control.stepping.BETA2_S", "s", "swing kp regain time (IV-B)"),
    ("γ", "pushlab.control.stepping.GAMMA_MPS", "m/s", "CoM speed that starts Phase 3 (IV-B)"),
    ("β3", "pushlab.control.stepping.BETA3_S", "s", "return to upright time (IV-B)"),
)
"""The paper's parameters: symbol, the constant that holds it, unit, meaning (paper section)."""


def _short(path: str) -> str:
    module, name = path.rsplit(".", 1)
    return f"`{module.rsplit('.', 1)[-1]}.{name}`"


def paper_parameters(src: Sources) -> str:
    rows = [[sym, f"{_constant(p):g}", unit or "-", meaning, _short(p)]
            for sym, p, unit, meaning in PAPER_PARAMETERS]
    return table(["symbol", "value", "unit", "meaning (paper section)", "code"], rows,
                 [False, True, False, False, False])


VERDICT = (
    ("lowest pelvis height", "PELVIS_LOW_FRACTION", "× standing", "pelvis_low"),
    ("CoM speed at the end", "SETTLED_COM_SPEED_MPS", "m/s", "not_settled"),
    ("trunk tilt at the end", "UPRIGHT_TILT_DEG", "deg", "not_settled"),
    ("in-place foot slide", "IN_PLACE_SLIDE_M", "m", "stepped"),
    ("lift-off that is a step", "LIFTOFF_MIN_S", "s", "stepped"),
)
"""The verdict's thresholds: quantity, constant of pushlab.sim.outcome, unit, failure reason."""
OUTCOME_MODULE = "pushlab.sim.outcome"


def verdict(src: Sources) -> str:
    """The thresholds of the "recovered" verdict."""
    rows = [[what, f"{_constant(f'{OUTCOME_MODULE}.{name}'):g}", unit, reason, f"`{name}`"]
            for what, name, unit, reason in VERDICT]
    return table(["quantity", "threshold", "unit", "failure reason", "constant"], rows,
                 [False, True, False, False, False]) + caption(f"Constants of `{OUTCOME_MODULE}`.")


def strategies(src: Sources) -> str:
    """Every registered strategy with its description and paper section."""
    described = _constant("pushlab.trials.registry.DESCRIPTIONS")
    lines = [f"- `{name}`: {text}" + ("" if section == "-" else f"; paper: {section}")
             for name, (text, section) in described.items()]
    return "".join(textwrap.fill(line, MAX_WIDTH, subsequent_indent="  ") + "\n" for line in lines)


# --- model ----------------------------------------------------------------------------------

def model_summary(src: Sources) -> str:
    m = src.output("model")
    rows = [["total mass [kg]", f"{m['total_mass_kg']:g}"], ["height [m]", f"{m['height_m']:.2f}"],
            ["internal hinge DoF [count]", str(m["internal_dof"])], ["nq, nv, nu [count]",
                                                                    f"{m['nq']}, {m['nv']}, {m['nu']}"],
            ["timestep [s]", f"{m['timestep_s']:g}"], ["friction cone", m["friction_cone"]],
            ["impratio [ratio]", f"{m['impratio']:g}"]]
    return table(["quantity", "value"], rows, [False, True]) + _made_with(src, "model")


def model_joints(src: Sources) -> str:
    """One row per joint of the left side and the trunk (the right side mirrors it)."""
    rows = []
    for j in src.output("model")["joints"]:
        if j["name"].startswith("right_"):
            continue
        axis = "".join(("-" if c < 0 else "") + a for a, c in zip("xyz", j["axis"], strict=True) if c)
        rows.append([j["name"].removeprefix("left_"), axis,
                     f"{_deg(j['range_deg'][0])}..{_deg(j['range_deg'][1])}", f"{j['torque_limit_nm']:g}",
                     f"{j['kp_nm_per_rad']:g}", f"{j['kd_nms_per_rad']:g}"])
    return table(["joint (per side)", "axis (left)", "range [deg]", "max torque [N m]", "kp [N m/rad]",
                  "kd [N m s/rad]"], rows, [False, False, True, True, True, True]) + _made_with(
        src, "model")


def model_bodies(src: Sources) -> str:
    m = src.output("model")
    rows = [[b.removeprefix("left_"), f"{kg:.3f}"] for b, kg in m["bodies"].items()
            if not b.startswith("right_")]
    return table(["body (per side)", "mass [kg]"], rows, [False, True])


def variants(src: Sources) -> str:
    """The model variants and what each changes (``pushlab.model.params.VARIANT_DOCS``)."""
    docs = _constant("pushlab.model.params.VARIANT_DOCS")
    return "".join(textwrap.fill(f"- `{k}`: {v}", MAX_WIDTH, subsequent_indent="  ") + "\n"
                   for k, v in docs.items())


# --- learned baseline ---------------------------------------------------------------------

def ppo_policy(src: Sources) -> str:
    p = src.json("policies/ppo/policy.json")
    arch = p["architecture"]
    rows = [["network", f"MLP {' x '.join(str(h) for h in arch['hidden'])}, {arch['activation']}"],
            ["observation, action [dims]", f"{p['obs_dim']}, {p['action_dim']}"],
            ["action scale [rad]", f"{p['action_scale_rad']:g}"],
            ["control period [s]", f"{p['control_dt_s']:g}"],
            ["training steps [count]", f"{p['num_timesteps']:,}"], ["seed", str(p["seed"])],
            ["model variant", p["variant"]]]
    return table(["policy", "value"], rows) + caption("From `policies/ppo/policy.json`.")


def _default(path: str, field_name: str) -> Callable[[Sources], str]:
    """A dataclass field's default (``pushlab.module.Class``), as prose shows it."""
    def value(src: Sources) -> str:
        import dataclasses

        cls = _constant(path)
        return f"{next(f.default for f in dataclasses.fields(cls) if f.name == field_name):g}"
    return value


def _argument_default(path: str, name: str) -> Callable[[Sources], str]:
    """A function's keyword default (``pushlab.module.function``), as prose shows it."""
    def value(src: Sources) -> str:
        import inspect

        return f"{inspect.signature(_constant(path)).parameters[name].default:g}"
    return value


def _config_value(rel: str, key: str) -> Callable[[Sources], str]:
    """A top-level value of a shipped YAML config."""
    def value(src: Sources) -> str:
        import yaml

        return f"{yaml.safe_load((src.root / rel).read_text())[key]:g}"
    return value


def bench(src: Sources) -> str:
    """``pushlab bench --all``: per strategy the controlled/raw ratio and where the time goes."""
    parts = ("physics", "strategy", "contact_qp", "recording")
    rows = [[f"`{r['strategy']}`", f"{_deg(r['direction_deg'])}, {_num(r['impulse_kgms'])}",
             f"{r['ratio']:.3f}", *[f"{100 * r['breakdown'][p]:.0f}" for p in parts]]
            for r in src.output("bench")]
    env = src.output("bench_env")
    return table(["strategy", "push [°, kg m/s]", "ratio [-]", "sim [%]", "ctrl [%]",
                  "QP [%]", "rec [%]"], rows, [False, False, *[True] * 5]) + caption(
        "ratio: controlled steps/s over raw mj_step of the same trial's servo commands, in one run; the "
        "parts are shares of the controlled time: sim the physics, ctrl the strategy but its "
        "contact QP, QP the contact QP, rec the recording. "
        f"The environment: {env['env_steps_per_s']:.0f} "
        f"env steps/s, physics ratio {env['ratio']:.3f}. " + _made_with(src, "bench", "bench_env").strip())


def control_rate(src: Sources) -> str:
    """``mixed``'s Table I maxima at the default control rate and at every physics step."""
    default = {r["direction_deg"]: r["max_impulse_kgms"] for r in _table1_rows(src)}
    fine = {r["direction_deg"]: r["max_impulse_kgms"] for r in src.output("control_rate_1khz")}
    directions = sorted(default, key=abs)
    rows = [["10 ms, 2 ms under the push and stepping", *[_num(default[d]) for d in directions]],
            ["1 ms (`control-1khz`)", *[_num(fine[d]) for d in directions]]]
    return table(["period", *[f"ΔP {_deg(d)}° [kg m/s]" for d in directions]], rows,
                 [False, *[True] * len(directions)]) + _made_with(src, "table1", "control_rate_1khz")


def envelope_mixed(src: Sources) -> str:
    """``pushlab envelope --strategy mixed``: max and robust max push per direction."""
    env = src.json("docs/figures/envelope_mixed.json")
    rows = env["rows"]  # type: ignore[index]
    body = [[_deg(r["direction_deg"]), _num(r["max_impulse_kgms"]), _num(r["robust_max_impulse_kgms"]),
             f"{r['robust_max_impulse_per_mass_mps']:.2f}",
             "-" if r["neighbour_ratio"] is None else f"{r['neighbour_ratio']:.2f}"] for r in rows]
    low = min(rows, key=lambda r: r["robust_max_impulse_per_mass_mps"])
    return table(["direction [°]", "max ΔP [kg m/s]", "robust ΔP [kg m/s]", "robust ΔP/M [m/s]",
                  "of neighbours [ratio]"], body, [True] * 5) + caption(
        f"Robust: every impulse on a {env['grid_kgms']:g} kg m/s grid below it recovers "  # type: ignore[index]
        "(the left half-plane is the mirror); of neighbours: the robust max over the mean of "
        f"its two neighbours'. Lowest: {low['robust_max_impulse_per_mass_mps']:.2f} m/s at "
        f"{_deg(low['direction_deg'])}°. Made with `{env['command']}` "  # type: ignore[index]
        "(`docs/figures/envelope_mixed.json`).")


TABLES: dict[str, Callable[[Sources], str]] = {f.__name__: f for f in (
    bench, control_rate, envelope_mixed,
    table1, table1_paper, table1_bounds, compare_maxpush, compare, in_place, limits, sagittal_bound, domains,
    single_step_samples, double_step_samples, robustness, robustness_crossover, verify_mixed,
    paper_parameters, verdict, strategies, model_summary, model_joints, model_bodies, variants, ppo_policy)}
"""Every table a page can ask for, by name."""


def _table1_value(direction: str, key: str, fmt: str) -> Callable[[Sources], str]:
    def value(src: Sources) -> str:
        row = next(r for r in _table1_rows(src) if r["direction"] == direction)
        return fmt.format(row[key])
    return value


VALUES: dict[str, Callable[[Sources], str]] = {
    **{f"table1.{d}.mps": _table1_value(d, "max_impulse_per_mass_mps", "{:.3f}")
       for d in ("forward", "sideways", "backward")},
    **{f"table1.{d}.kgms": _table1_value(d, "max_impulse_kgms", "{:.2f}")
       for d in ("forward", "sideways", "backward")},
    "compare.push_set": push_set,
    "dataset.cost_ratio": lambda s: f"{s.output('dataset_cost')['ratio']:.2f}",
    "maxpush.tol_kgms": _argument_default("pushlab.search.maxpush.maxpush", "tol_kgms"),
    "maxpush.grid_kgms": _argument_default("pushlab.search.maxpush.maxpush", "grid_kgms"),
    "table1.tol_kgms": _config_value("configs/table1.yaml", "tol_kgms"),
    "table1.grid_kgms": _config_value("configs/table1.yaml", "grid_kgms"),
    "protocol.duration_s": _default("pushlab.sim.push.PushSpec", "duration_s"),
    "protocol.settle_s": _default("pushlab.trials.spec.TrialSpec", "settle_s"),
    "model.mass_kg": lambda s: f"{s.output('model')['total_mass_kg']:g}",
    "model.height_m": lambda s: f"{s.output('model')['height_m']:.2f}",
    "model.dof": lambda s: str(s.output("model")["internal_dof"]),
    "model.nq": lambda s: str(s.output("model")["nq"]),
    "model.nv": lambda s: str(s.output("model")["nv"]),
    "single_step.samples": lambda s: str(len(s.json("policies/single-step.json")["samples"])),
    "double_step.samples": lambda s: str(len(s.json("policies/double-step.json")["samples"])),
    "ppo.steps": lambda s: f"{s.json('policies/ppo/policy.json')['num_timesteps']:,}",
}
"""Every number a page's prose can ask for, by name."""
