"""Markdown formatting shared by the generated doc tables (scripts/docs_tables.py)."""


def markdown(head, body):
    """A Markdown table: the header cells, then one line per row of cells."""
    return ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)] + [
        "| " + " | ".join(str(c) for c in line) + " |" for line in body]


def pct(x, digits=1):
    """x as a percentage: 0.052 -> '5.2 %'."""
    return f"{100 * x:.{digits}f} %"
