"""Markdown pieces of the report (tools/experiments/make_report.py and its
section modules)."""


def g4(value):
    """Four significant digits, or a dash for None."""
    return "—" if value is None else f"{value:.4g}"


def table(header, rows):
    """A Markdown table; a '|' inside a cell (e.g. a fall_detail) is escaped."""
    def line(cells):
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"
    return "\n".join([line(header), "|" + "---|" * len(header)] + [line(r) for r in rows])
