"""The report's sections on the fidelity of the §4 reproduction (issue 16),
for tools/experiments/make_report.py:

  pd_reading_section   tools/experiments/pd_study.py's table: every reading
                       of §4.4's PD servo, its limits and costs, the closest
                       one and the report's `pd`
  hip_or_com_section   Figs. 5 and 7: the hip's or the centre of mass's
                       motion, from the figure manifest (plot_report.py)

Every number comes from the study's JSON, results.json or the manifest; the
paper's numbers come in through make_report's PAPER.
"""
from biped_experiments import labels, pd_readings, protocol
from biped_experiments.markdown import g4, table

# Words of the table's columns per quantity: name, unit, how a value reads.
QUANTITY = {"impulse_ns": ("impulse", "N·s", lambda v: f"{v:g} N·s"),
            "torso_mass_scale": ("torso scale", "×", lambda v: f"×{v:g}")}


def limit_cell(limit):
    """A find_limit result (study JSON node) in a table cell: the limit, where
    it first falls and why, and survival above that fall."""
    value = limit["limit"].num_or_none()
    first_fall = limit["first_fall"].num_or_none()
    if first_fall is None:
        return f"≥ {g4(limit['range']['hi'].num())} (whole range)"
    run = limit["first_fall_run"]
    fall = (f"{run['fall_reason'].string()} at {run['fall_time'].num():.2f} s"
            if run["fell"].boolean() else "fell")
    if value is None:
        return f"falls undisturbed ({fall})"
    text = f"**{g4(value)}** (falls at {g4(first_fall)}: {fall})"
    above = limit["non_monotonic_survivals"].numbers()
    if above:
        text += (f"; survives again at {', '.join(f'{v:g}' for v in above)}, up to "
                 f"{g4(limit['largest_survived'].num_or_none())}")
    return text


def cost_cell(run):
    """∫uᵀu of the scan's run at a paper's point, or where it fell (a dash:
    not run, the reading falls undisturbed)."""
    if run.value is None:
        return "—"
    if run["fell"].boolean():
        return f"fell at {run['fall_time'].num():.2f} s"
    return f"{run['sum_sq_torque'].num():.1f}"


def reading_text(settings):
    """'continuous, |u1| ≤ 50, |u2..u5| ≤ 500 N·m, gait feedforward, by time
    since impact, held past T' from a reading's recorded settings."""
    return (f"{labels.pd_rate_text(settings)}, {labels.pd_torque_limits_text(settings)}, "
            f"{labels.pd_feedforward_text(settings)}, {labels.pd_reference_text(settings)}")


def score_text(node):
    value = node.num_or_none()
    return "—" if value is None else f"{value:.3f}"


def reading_limits_text(entry):
    limits = entry["limits"]
    return (f"impulse {limit_cell(limits['impulse_ns'])}, torso "
            f"{limit_cell(limits['torso_mass_scale'])}; score {score_text(entry['score'])}")


def walks_at(entry, quantity):
    """Whether a reading walked the whole run at the paper's point."""
    run = entry["at_targets"][quantity]
    return run.value is not None and not run["fell"].boolean()


def rhc_over_pd(entry, quantity, rhc_cost):
    run = entry["at_targets"][quantity]
    if not walks_at(entry, quantity):
        return "—"
    return f"{rhc_cost / run['sum_sq_torque'].num():.2f}"


def pd_reading_section(study, results, paper):
    """The study's table and what it chose.  results: make_report's Results
    (the paper's RHC and PD at the paper's points); paper: make_report's
    PAPER."""
    readings = study["readings"].items()
    best = study["best"].num_or_none()
    default = study["default_pd"]["reading"].num_or_none()
    targets = {q: study["targets"][q].num() for q in QUANTITY}
    contact = study["contact"].string()
    cases = {q: protocol.case_name(q, targets[q]) for q in QUANTITY}
    rhc = {q: results.run(results.rhc, cases[q], contact) for q in QUANTITY}
    rhc_costs = {q: None if run.fell else run.cost() for q, run in rhc.items()}

    rows = []
    for entry in readings:
        index = entry["index"].num()
        mark = [w for w, k in (("closest", best), ("the report's `pd`", default)) if k == index]
        settings = entry["settings"]
        cells = [f"{index:.0f}" + (f" ({', '.join(mark)})" if mark else ""),
                 labels.pd_rate_text(settings), labels.pd_torque_limits_text(settings),
                 "on" if settings["pd_feedforward"].boolean() else "off",
                 labels.PD_REFERENCE_TEXT[settings["pd_reference"].string()]]
        cells += [limit_cell(entry["limits"][q]) for q in QUANTITY]
        cells += [cost_cell(entry["at_targets"][q]) for q in QUANTITY]
        cells += [rhc_over_pd(entry, "impulse_ns", rhc_costs["impulse_ns"])
                  if rhc_costs["impulse_ns"] is not None else "—",
                  score_text(entry["score"])]
        rows.append(cells)
    header = ["#", "rate", "torque limits", "feedforward", "reference",
              "largest impulse survived (N·s)", "largest torso scale survived",
              f"∫uᵀu at {targets['impulse_ns']:g} N·s", f"∫uᵀu at ×{targets['torso_mass_scale']:g}",
              f"RHC / PD at {targets['impulse_ns']:g} N·s", "score"]

    searches = study["searches"]
    run_flags = study["run_flags"]
    search_text = "; ".join(
        f"{QUANTITY[q][0]} scan {searches[q]['lo'].num():g}…{searches[q]['hi'].num():g} step "
        f"{searches[q]['step'].num():g}, bisection to {searches[q]['tolerance'].num():g}"
        for q in QUANTITY)
    within = study["within"].num()
    parts = [
        "## The PD servo's reading (§4.4)", "",
        "§4.4 gives the PD's gains (1000 and 10 on every joint) and its limits, not its rate, "
        "torque saturation, feedforward or what indexes its reference "
        "(`include/biped/pd_controller.h` quotes the sentence each option reads). "
        f"`tools/experiments/pd_study.py` measured every reading on the {contact} foot, "
        f"{run_flags['duration_s'].num():g} s from the gait, pushed at "
        f"{run_flags['impulse_time_s'].num():g} s ({search_text}; ∫uᵀu at the paper's points "
        f"where it survives): {len(readings)} readings, {study['simulate_runs'].num():.0f} "
        f"simulations in {study['elapsed_s'].num():.1f} s. Score: {study['scoring'].string()}; "
        f"a reading agrees with the paper when its score is at most {within:g}. "
        f"RHC / PD: the RHC's ∫uᵀu at {targets['impulse_ns']:g} N·s "
        f"({rhc['impulse_ns'].cost_text()}) over the reading's, where it walks the whole run "
        f"(paper: {paper['cost_rhc_' + cases['impulse_ns']] / paper['cost_pd_' + cases['impulse_ns']]:.2f}).", "",
        table(header, rows), ""]
    lines = verdict_lines(study, within, targets) + e4_lines(results, contact, cases, paper)
    parts += [f"- {line}" for line in lines] + [""]
    return "\n".join(parts)


def verdict_lines(study, within, targets):
    entries = {e["index"].num(): e for e in study["readings"].items()}
    best = study["best"].num_or_none()
    lines = []
    if best is None:
        lines.append("Every reading falls undisturbed.")
        return lines
    closest = entries[best]
    score = closest["score"].num()
    lines.append(f"Closest: reading {best:.0f} ({reading_text(closest['settings'])}): "
                 f"{reading_limits_text(closest)}.")
    if score <= within:
        lines.append(f"Reading {best:.0f} comes within {within:.0%} of both of the paper's "
                     "limits.")
    else:
        def torso_limit(e):
            return pd_readings.limit_value(e["limits"]["torso_mass_scale"].value)
        torso = [t for t in map(torso_limit, entries.values()) if t is not None]
        line = (f"No reading comes within {within:.0%} of both of the paper's limits: no "
                f"reading's torso limit exceeds ×{g4(max(torso))} "
                f"(paper ×{targets['torso_mass_scale']:g})")
        survivors = sorted(k for k, e in entries.items() if walks_at(e, "impulse_ns"))
        if survivors:
            line += (f", and the readings that survive {targets['impulse_ns']:g} N·s ("
                     f"{', '.join(f'{k:.0f}' for k in survivors)}) survive at most "
                     f"×{g4(max(torso_limit(entries[k]) for k in survivors))}")
        lines.append(line + ". The report's PD keeps the most faithful reading (README, \"The PD "
                     "servo's reading\").")
    default = study["default_pd"]
    index = default["reading"].num_or_none()
    if index is None:
        lines.append(f"The report's `{default['label'].string()}` "
                     f"({reading_text(default['settings'])}) is none of the readings.")
    else:
        lines.append(f"The report's `{default['label'].string()}` is reading {index:.0f}"
                     + (", the closest." if index == best else
                        f"; the closest is reading {best:.0f}."))
    variant = study["past_end_variant"]
    if variant.value is not None:
        lines.append(f"Reading {variant['variant_of'].num():.0f} with the reference "
                     f"{labels.PD_PAST_END_TEXT[variant['settings']['pd_past_end'].string()]}: "
                     f"{reading_limits_text(variant)}.")
    return lines


def e4_lines(results, contact, cases, paper):
    """E4 at the paper's points with the report's PD (results.json's runs):
    the RHC / PD ratio where both walk the whole run, or where and why not."""
    lines = []
    for quantity, case in cases.items():
        rhc, pd = results.run(results.rhc, case, contact), results.run(results.pd, case, contact)
        where = QUANTITY[quantity][2](pd.options[quantity].num())
        ratio = paper[f"cost_rhc_{case}"] / paper[f"cost_pd_{case}"]
        if not rhc.fell and not pd.fell:
            lines.append(f"E4 at {where}: RHC / PD ∫uᵀu = {rhc.cost():.1f} / {pd.cost():.1f} = "
                         f"{rhc.cost() / pd.cost():.2f} (paper {ratio:.2f}), both walking "
                         f"{pd.options['duration_s'].num():g} s.")
            continue
        fallen = [(name, run) for name, run in (("RHC", rhc), ("PD", pd)) if run.fell]
        errors = ", ".join(f"{e:.2f}" for e in pd.poincare()) or "none"
        lines.append(
            f"E4 at {where} cannot compare like with like (paper {ratio:.2f}): "
            + "; ".join(f"the {name} falls ({run.fall_detail_text()})" for name, run in fallen)
            + f"; the report's PD's impacts before it have Poincaré errors {errors} (the "
            "distance of each post-impact state to the gait's). The comparison at the PD's "
            "own limits is above.")
    return lines


def hip_or_com_section(manifest, paper):
    """Figs. 5 and 7 against the hip's and the centre of mass's motion in our
    E1 and E2 (the manifest's hip_and_com of those figures)."""
    top = paper["fig5_velocity_axis_mps"][1]
    low, high = paper["fig5_position_axis_m"]
    rows, verdicts = [], []
    for entry in manifest["figures"].items():
        if not entry.has("hip_and_com") or entry["paper_figure"].string() == "(none)":
            continue
        found = entry["hip_and_com"]
        hip, com = found["hip"], found["com"]
        figure = entry["paper_figure"].string()
        run = entry["runs"][0].string()
        peaks = {}
        cells = [figure, f"`{run}`"]
        for point in (hip, com):
            cells.append(f"{point['x_rel_min'].num():.3f} … {point['x_rel_max'].num():.3f}")
        for name, point in (("hip", hip), ("com", com)):
            peak = point["peak_vx_after_push"].num_or_none()
            peaks[name] = peak
            cells.append(f"{point['max_vx_before_push'].num():.2f}")
            cells.append("—" if peak is None else
                         f"{peak:.2f} at {point['peak_time'].num():.2f} s")
        rows.append(cells)
        if peaks["hip"] is not None and peaks["com"] is not None:
            verdicts.append((figure, peaks["hip"], peaks["com"]))
    header = ["paper", "run", "hip x rel. (m)", "CoM x rel. (m)", "hip ẋ max before push",
              "hip ẋ peak after push (m/s)", "CoM ẋ max before push",
              "CoM ẋ peak after push (m/s)"]
    hip_fits = all(h <= top for _, h, _ in verdicts)
    com_fits = all(c <= top for _, _, c in verdicts)
    peaks = "; ".join(f"{f}: hip {h:.2f} m/s, centre of mass {c:.2f} m/s" for f, h, c in verdicts)
    if com_fits and not hip_fits:
        verdict = (f"The paper's velocity axis (up to {top:g} m/s) holds the centre of mass's "
                   f"peak after the push but not the hip's ({peaks}): its axes support the centre "
                   "of mass, as Fig. 5a's label x_com says, not the captions' hip.")
    elif hip_fits:
        verdict = (f"Both peaks fit the paper's velocity axis (up to {top:g} m/s; {peaks}): the "
                   "axes do not tell the hip from the centre of mass.")
    else:
        verdict = (f"Neither peak fits the paper's velocity axis (up to {top:g} m/s; {peaks}).")
    return "\n".join([
        "## Figs. 5 and 7: hip or centre of mass?", "",
        "The captions of Figs. 5 and 7 say \"the horizontal position of the hip\" and its "
        f"velocity, but Fig. 5a's axis is labelled x_com ({low:g} … {high:g} m) and Fig. 5b's "
        f"velocity axis ends at {top:g} m/s. Our E1 and E2 figures draw both; from their "
        "time series' rows (every 10 ms and at each impact), relative to the stance ankle:", "",
        table(header, rows), "", verdict, ""])
