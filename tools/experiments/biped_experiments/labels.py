"""Labels of the report and the figures, built from what a run recorded in its
simulate summary (docs/conventions.md §8: "options" and the controller's
rhc_... / pd_... fields), never typed: a label cannot disagree with its run.
Every function takes a results.Node of one run's summary."""


def length_text(m):
    """A small length for a reader: in m with an exponent below 0.1 mm, else
    in mm."""
    return f"{m:.1e} m" if abs(m) < 1e-4 else f"{1000 * m:.3g} mm"


def ms_text(seconds):
    return f"{1000 * seconds:g} ms"


def push_text(options):
    """'40 N·s push at 2.21 s'."""
    return f"{options['impulse_ns'].num():g} N·s push at {options['impulse_time_s'].num():g} s"


def disturbance_text(summary):
    """What a run faces: 'no push', '40 N·s push at 2.21 s, torso ×1.5',
    'start at rest (q = 0, q̇ = 0)'."""
    options = summary["options"]
    parts = []
    if summary["start"].string() == "rest":
        parts.append("start at rest (q = 0, q̇ = 0)")
    if options["impulse_ns"].num() != 0:
        parts.append(push_text(options))
    torso = options["torso_mass_scale"].num()
    if torso != 1:
        parts.append(f"torso ×{torso:g}")
    return ", ".join(parts) or "no push"


def contact_text(options):
    """'pinned foot', 'unilateral foot, μ = 1'."""
    contact = options["contact"].string()
    if contact == "pinned":
        return "pinned foot"
    mu = options["friction_mu"].num_or_none()
    return f"{contact} foot, μ = {'∞' if mu is None else f'{mu:g}'}"


def rhc_settings_text(summary):
    """'Tc = 30 ms, Sf scale 10000', or 'Tc = 10 ms, endpoint: the gait's
    cost-to-go' (summary rhc_endpoint, written only for that endpoint)."""
    tc = f"Tc = {ms_text(summary['rhc_horizon_s'].num())}"
    if summary.has("rhc_endpoint"):
        endpoint = summary["rhc_endpoint"]
        if endpoint.string() != "cost_to_go":
            raise endpoint.error(f"unknown endpoint '{endpoint.string()}' (known: cost_to_go)")
        return f"{tc}, endpoint: the gait's cost-to-go"
    return f"{tc}, Sf scale {summary['rhc_endpoint_scale'].num():g}"


def pd_rate_text(summary):
    """'continuous' or 'sampled every 10 ms'."""
    rate = summary["pd_rate"].string()
    if rate == "continuous":
        return rate
    return f"{rate} every {ms_text(summary['options']['control_period_s'].num())}"


def pd_torque_limits_text(summary):
    """'|u1| ≤ 50, |u2..u5| ≤ 500 N·m', '|u| ≤ 500 N·m', 'no torque limit' (a
    limit recorded as null is none)."""
    ankle = summary["pd_ankle_torque_limit_nm"].num_or_none()
    others = summary["pd_knee_hip_torque_limit_nm"].num_or_none()
    if ankle is None and others is None:
        return "no torque limit"
    if ankle == others:
        return f"|u| ≤ {ankle:g} N·m"
    return (f"|u1| {'unlimited' if ankle is None else f'≤ {ankle:g}'}, |u2..u5| "
            f"{'unlimited' if others is None else f'≤ {others:g} N·m'}")


def pd_feedforward_text(summary):
    return "gait feedforward" if summary["pd_feedforward"].boolean() else "no feedforward"


PD_REFERENCE_TEXT = {"time": "by time since impact", "hip_x": "by hip-x phase"}
PD_PAST_END_TEXT = {"hold": "held past T", "extrapolate": "extrapolated past T"}


def pd_reference_text(summary):
    """'by time since impact, held past T'."""
    reference, past_end = summary["pd_reference"], summary["pd_past_end"]
    for node, known in ((reference, PD_REFERENCE_TEXT), (past_end, PD_PAST_END_TEXT)):
        if node.string() not in known:
            raise node.error(f"unknown value '{node.string()}' (known: {', '.join(known)})")
    return f"{PD_REFERENCE_TEXT[reference.string()]}, {PD_PAST_END_TEXT[past_end.string()]}"


def pd_settings_text(summary):
    """'Kp 1000, Kd 10, gait feedforward, continuous, |u1| ≤ 50, |u2..u5| ≤
    500 N·m, reference by time since impact, held past T'."""
    return (f"Kp {summary['pd_kp'].num():g}, Kd {summary['pd_kd'].num():g}, "
            f"{pd_feedforward_text(summary)}, {pd_rate_text(summary)}, "
            f"{pd_torque_limits_text(summary)}, reference {pd_reference_text(summary)}")


# simulate's --controller -> the text of the settings its summary records.
SETTINGS_TEXT = {"rhc": rhc_settings_text, "pd": pd_settings_text}


def settings_text(summary):
    """'Tc = 30 ms, Sf scale 10000' or pd_settings_text's."""
    node = summary["controller"]
    kind = node.string()
    if kind not in SETTINGS_TEXT:
        raise node.error(f"unknown controller '{kind}' (known: {', '.join(SETTINGS_TEXT)})")
    return SETTINGS_TEXT[kind](summary)


def controller_text(label, description, summary):
    """'RHC rhc, working setting (Tc = 30 ms, Sf scale 10000)'."""
    return (f"{summary['controller'].string().upper()} `{label}`, {description} "
            f"({settings_text(summary)})")
