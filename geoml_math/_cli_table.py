"""What ``geoml-math`` prints: the check table, the clean and compare summaries.

Plain text for people (``--json`` prints the reports themselves): one row a
count with a note on what a non-zero count means, numbers to three decimals
with thousands separators so that mine-grid coordinates show in full, and
counts with thousands separators too.  Every column is as wide as what it
holds (a value never runs into its note, a count into the next column).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

__all__ = [
    "format_number",
    "format_count",
    "columns",
    "check_table",
    "report_lines",
    "print_clean",
    "print_compare",
]


def format_number(x: float) -> str:
    """Three decimals with thousands separators: mine-grid coordinates in full."""
    if x == 0:
        return "0"
    if abs(x) >= 1e13 or abs(x) < 1e-3:
        return f"{x:.6g}"
    return f"{x:,.3f}"


def format_count(n: int) -> str:
    """A count with thousands separators, like the coordinates."""
    return f"{n:,}"


def columns(
    header: Sequence[str],
    rows: Sequence[Sequence[str]],
    left: Sequence[bool],
    minimum: Sequence[int] | None = None,
) -> list[str]:
    """``header`` and ``rows`` as lines of columns two spaces apart, each as
    wide as its widest cell (and at least ``minimum[k]``); ``left[k]``:
    column ``k`` is aligned left (else right, for numbers).  Trailing spaces
    are dropped.

    Examples
    --------
    >>> columns(["name", "n"], [["a", "1"], ["bb", "1,000"]], [True, False])
    ['name      n', 'a         1', 'bb    1,000']
    """
    widths = [max(len(c) for c in col) for col in zip(header, *rows, strict=True)]
    if minimum is not None:
        widths = [max(w, m) for w, m in zip(widths, minimum, strict=True)]
    return [
        "  ".join(
            f"{c:<{w}}" if is_left else f"{c:>{w}}"
            for c, w, is_left in zip(row, widths, left, strict=True)
        ).rstrip()
        for row in (header, *rows)
    ]


#: The per-layer table's columns: (header, aligned left, cell of a report).
_LAYER_COLUMNS = (
    ("triangles", False, lambda q: format_count(q["triangles"])),
    ("open", False, lambda q: format_count(q["open_edges"])),
    ("reversed", False, lambda q: format_count(q["reversed_edges"])),
    ("degen", False, lambda q: format_count(q["degenerate_faces"])),
    ("sliver", False, lambda q: format_count(q["sliver_faces"])),
    ("twins", False, lambda q: format_count(q["twinned_face_groups"])),
    ("on 3", False, lambda q: format_count(q["edge_valence"]["3"])),
    ("on 4", False, lambda q: format_count(q["edge_valence"]["4"])),
    ("on 5+", False, lambda q: format_count(q["edge_valence"]["5+"])),
    ("cross", False, lambda q: _crossing_cell(q)),
    ("pieces", False, lambda q: format_count(q["components"])),
    ("closed", True, lambda q: "yes" if q["closed"] else "no"),
    ("area", False, lambda q: format_number(q["area"])),
    ("volume", False, lambda q: _volume_cell(q)),
)


def _crossing_cell(q: dict) -> str:
    """The crossing pairs of a layer: ``-`` not looked for, ``N+`` at least."""
    n = q["self_intersections"]
    if n is None:
        return "-"
    return format_count(n) + ("+" if q.get("crossing_search_complete") is False else "")


def check_table(entry: dict) -> str:
    """One ``check`` entry as text: the file, its report, a table per layer."""
    r = entry["report"]
    lines = []
    what = entry["format"].upper()
    if entry.get("entities"):
        kinds = ", ".join(
            f"{format_count(c['entities'])} {k}"
            + (
                f" ({format_count(c['faces'])} faces)"
                if c["faces"] != c["entities"]
                else ""
            )
            for k, c in entry["entities"].items()
        )
        n_layers = len(entry.get("layers", {}))
        what += f": {kinds} on {format_count(n_layers)} layer{'s' * (n_layers != 1)}"
    lines.append(f"{entry['file']}  ({what})")
    lines.extend(
        report_lines(r, entry["defects"], indent="  ", warned=entry.get("warnings"))
    )
    layers = entry.get("layers", {})
    if len(layers) > 1:
        lines.append("  per layer:")
        header = ["layer", *(c[0] for c in _LAYER_COLUMNS)]
        rows = [
            [name, *(cell(item["report"]) for _, _, cell in _LAYER_COLUMNS)]
            for name, item in layers.items()
        ]
        left = [True, *(c[1] for c in _LAYER_COLUMNS)]
        lines.extend("    " + line for line in columns(header, rows, left))
    return "\n".join(lines)


#: What each reason for no volume is called in the table.
NO_VOLUME_WORDS = {
    "open": "open",
    "non_manifold": "non-manifold",
    "inconsistent_winding": "inconsistently wound",
    "self_intersecting": "self-intersecting",
    "crossing_search_stopped": "crossing search stopped before it",
    "no_triangles": "no triangles",
}


def _volume_cell(r: dict) -> str:
    """The volume, or ``-`` when there is none."""
    return "-" if r["volume"] is None else format_number(r["volume"])


def _no_volume(reasons: list[str]) -> str:
    return "no volume: " + ", ".join(NO_VOLUME_WORDS[c] for c in reasons)


#: Components listed one by one before "... and k more".
LISTED_COMPONENTS = 10


#: The narrowest the value column of a report is (its look with small
#: numbers); a wider value widens it for every row.
VALUE_WIDTH = 14


def report_lines(
    r: dict, found: list[dict], indent: str, warned: list[dict] | None = None
) -> list[str]:
    """The lines of one surface report, its defects (``found``) and then
    its warnings (``warned``) last; "no defects found" only without either.

    Three columns: the name, the value and a note; the value column is as
    wide as the widest value that has a note beside it (at least
    :data:`VALUE_WIDTH`), so no value runs into its note.
    """
    counts, shape = _defect_rows(r), _shape_rows(r)
    box = _box_rows(r["bounding_box"])
    noted = [line[1] for line in (*counts, *shape) if len(line) > 2 and line[2]]
    width = max([VALUE_WIDTH, *map(len, noted)]) + 2

    def row(name, value, note=""):
        return f"{indent}{name:<21}{value:<{width}}{note}".rstrip()

    out = [row(*line) for line in counts]
    out += [row(*line) for line in shape]
    out += _component_lines(r, indent)
    out += [row(*line) for line in box]
    if found:
        out.append(f"{indent}DEFECTS: " + "; ".join(d["message"] for d in found))
        out.append(f"{indent}  (geoml-math clean IN -o OUT repairs what can be)")
    elif not warned:
        out.append(f"{indent}no defects found")
    counted = {d["code"] for d in found}  # --strict: a warning is a defect
    for w in warned or ():
        if w["code"] not in counted:
            out.append(f"{indent}WARNING: {w['message']}")
            out.append(f"{indent}  ({WARNING_ADVICE[w['code']]})")
    return out


#: What the table says under each warning.
WARNING_ADVICE = {
    "triangle_soup": "a coarser --precision may weld them; a warning, not a "
    "defect: exit 0 unless --strict",
}


def _component_lines(r: dict, indent: str) -> list[str]:
    """One line per component (the first few) when there are several."""
    comps = r["per_component"]
    if len(comps) < 2:
        return []
    out = [f"{indent}per component:"]
    listed = comps[:LISTED_COMPONENTS]
    index_width = max(4, *(len(format_count(c["index"])) for c in listed))
    count_width = max(8, *(len(format_count(c["triangles"])) for c in listed))
    for c in listed:
        n = c["triangles"]
        what = (
            f"volume {format_number(c['volume'])}"
            + ("" if c["outward"] else " (wound inward)")
            if c["volume"] is not None
            else _no_volume(c["no_volume"])
        )
        out.append(
            f"{indent}  {format_count(c['index']):>{index_width}}  "
            f"{format_count(n):>{count_width}} triangle{'s' * (n != 1):<1}  "
            f"area {format_number(c['area'])}, {what}"
        )
    if len(comps) > LISTED_COMPONENTS:
        more = format_count(len(comps) - LISTED_COMPONENTS)
        out.append(f"{indent}  ... and {more} more")
    return out


def _defect_rows(r: dict) -> list[tuple[str, ...]]:
    """(name, value, note) of the counts, a note where a count is not zero."""
    v = r["edge_valence"]
    twins = f"{format_count(r['twinned_faces'])} triangles lying on one another"
    counts = [
        ("open edges", r["open_edges"], "outline of a sheet, or holes in a body"),
        ("reversed edges", r["reversed_edges"], "some triangles face the wrong way"),
        ("degenerate faces", r["degenerate_faces"], "triangles with no area"),
        ("sliver faces", r["sliver_faces"], "needles and caps: (almost) no area"),
        ("twinned face groups", r["twinned_face_groups"], twins),
        ("edges on 3 faces", v["3"], "a flap or fin on an edge"),
        ("touching edges", v["4"], "on 4 faces: two pieces meet along a line"),
        ("edges on 5+ faces", v["5+"], "three or more pieces meet along a line"),
    ]
    comps = r["components"]
    return [
        (
            "vertices",
            format_count(r["vertices"]),
            f"{format_count(r['welded_vertices'])} distinct once welded",
        ),
        ("triangles", format_count(r["triangles"])),
        *((name, format_count(n), note if n else "") for name, n, note in counts),
        _crossing_row(r),
        ("components", format_count(comps), _components_note(r)),
    ]


def _components_note(r: dict) -> str:
    """How many components are closed and wound inward, and a soup's single
    triangles."""
    notes = []
    if r["closed_components"]:
        notes.append(
            f"{format_count(r['closed_components'])} closed, "
            f"{format_count(r['inward_components'])} wound inward"
        )
    if r.get("soup"):
        singles = format_count(r["single_triangle_components"])
        notes.append(f"{singles} single triangles: a triangle soup")
    return "; ".join(notes)


def _crossing_row(r: dict) -> tuple[str, str, str]:
    """(name, value, note) of the crossing pairs: their count, "at least"
    when the search stopped at its budget."""
    n = r["self_intersections"]
    if n is None:
        return ("self-intersections", "not looked for", "")
    if r.get("crossing_search_complete") is False:
        return (
            "self-intersections",
            f"at least {format_count(n)}",
            "pairs of triangles that cross; the search stopped there "
            "(--max-crossing-pairs)",
        )
    note = "pairs of triangles that cross" if n else ""
    return ("self-intersections", format_count(n), note)


def _shape_rows(r: dict) -> list[tuple[str, ...]]:
    """(name, value, note) of what the surface is: closed, single valued,
    its area and volume (or why it has none)."""
    closed = r["closed"]
    if r["volume"] is not None:
        volume = (
            format_number(r["volume"]),
            "cubic units"
            + ("" if r["signed_volume"] > 0 else "; wound inward (clean turns it)"),
        )
    else:
        volume = ("none", _no_volume(r["no_volume"]).split(": ", 1)[1])
    return [
        (
            "closed",
            "yes" if closed else "no",
            "a body: it has an inside" if closed else "a sheet (or a body with holes)",
        ),
        (
            "single valued",
            "yes" if r["single_valued"] else "no",
            "one height over each (x, y)"
            if r["single_valued"]
            else "folds, overhangs or an underside",
        ),
        ("area", format_number(r["area"]), "square units of the coordinates"),
        ("volume", *volume),
    ]


def _box_rows(box: dict) -> list[tuple[str, ...]]:
    """(name, value) of the bounding box, none when there is no point."""
    if box["min"] is None:
        return []
    lo, hi = box["min"], box["max"]
    return [
        ("bounding box", "x " + f"{format_number(lo[0])} .. {format_number(hi[0])}"),
        ("", f"y {format_number(lo[1])} .. {format_number(hi[1])}"),
        ("", f"z {format_number(lo[2])} .. {format_number(hi[2])}"),
        ("", f"diagonal {format_number(box['diagonal'])}"),
    ]


def print_clean(
    src: object,
    out: object,
    before: dict,
    after: dict,
    steps: dict[str, int],
    remaining: list[dict],
) -> None:
    """What ``clean`` did: the counts before and after, the steps' tallies,
    and each defect left with why (``remaining``, dicts with ``message``
    and ``why``)."""
    keys = [
        ("welded_vertices", "vertices used"),
        ("triangles", "triangles"),
        ("open_edges", "open edges"),
        ("reversed_edges", "reversed edges"),
        ("degenerate_faces", "degenerate faces"),
        ("sliver_faces", "sliver faces"),
        ("twinned_face_groups", "twinned face groups"),
        ("components", "components"),
        ("inward_components", "inward components"),
    ]
    rows = [
        [label, format_count(before[key]), format_count(after[key])]
        for key, label in keys
    ]
    for key, label in (
        ("3", "edges on 3 faces"),
        ("4", "touching edges"),
        ("5+", "edges on 5+ faces"),
    ):
        was, now = before["edge_valence"][key], after["edge_valence"][key]
        rows.append([label, format_count(was), format_count(now)])
    for label, cell in (
        ("area", lambda r: format_number(r["area"])),
        ("volume", _volume_cell),
    ):
        rows.append([label, cell(before), cell(after)])
    print(f"cleaned {src} -> {out}")
    header = ["", "before", "after"]
    for line in columns(header, rows, [True, False, False], [19, 20, 18]):
        print(f"  {line}")
    print(
        "  steps: dropped {dropped_degenerate_or_twinned:,} degenerate or twinned "
        "triangles; copied {split_vertices:,} vertices to split touching edges; "
        "flipped {flipped_triangles:,} triangles in {flipped_components:,} "
        "piece{s}; dropped {dropped_small_triangles:,} triangles in "
        "{dropped_small_components:,} small components; slivers: split "
        "{split_sliver_caps:,} caps into their neighbours, collapsed "
        "{collapsed_sliver_edges:,} short edges, dropped {dropped_slivers:,} "
        "triangles".format(s="s" * (steps["flipped_components"] != 1), **steps)
    )
    if remaining:
        print("  STILL:")
        for d in remaining:
            print(f"    {d['message']}: {d['why']}")
    else:
        print("  no defects left")


def print_compare(args: argparse.Namespace, result: dict) -> None:
    """What ``compare`` found: both surfaces' counts and the distances."""
    a, b = result["new"], result["reference"]
    print(f"new        {args.new}")
    print(f"reference  {args.reference}")
    rows = [
        [key.replace("_", " "), format_count(a[key]), format_count(b[key])]
        for key in (
            "vertices",
            "triangles",
            "open_edges",
            "reversed_edges",
            "components",
        )
    ]
    rows.append(["area", format_number(a["area"]), format_number(b["area"])])
    rows.append(["volume", _volume_cell(a), _volume_cell(b)])
    for line in columns(
        ["", "new", "reference"], rows, [True, False, False], [19, 14, 14]
    ):
        print(f"  {line}")
    rows = [
        [
            label,
            *(
                format_number(result["deviation"][key][k])
                for k in ("mean", "p95", "max")
            ),
        ]
        for key, label in (
            ("new_to_reference", "new -> reference"),
            ("reference_to_new", "reference -> new"),
        )
    ]
    header = ["distance", "mean", "95%", "max"]
    for line in columns(header, rows, [True, False, False, False], [19, 14, 14, 14]):
        print(f"  {line}")
    at = ", ".join(
        format_number(x) for x in result["deviation"]["reference_to_new"]["max_at"]
    )
    print(f"  Hausdorff distance   {format_number(result['hausdorff'])}")
    print(f"  farthest on the reference at ({at})")
    print(f"  area difference      {format_number(result['area_difference'])}")
    if result["volume_difference"] is None:
        which = " and ".join(result["no_volume_difference"])
        print(f"  volume difference    none: no volume for the {which}")
    else:
        print(f"  volume difference    {format_number(result['volume_difference'])}")
    if result["beyond"]:
        print("  BEYOND TOLERANCE: " + "; ".join(result["beyond"]))
    else:
        print(f"  within tolerance {args.tolerance:g}")


#: C0 controls but tab, line feed and carriage return; DEL; the C1 controls:
#: what a terminal reads as commands (ESC starts colour, title and cursor
#: sequences).  Each becomes its escape, e.g. ``\x1b``.
_CONTROLS = {
    code: f"\\x{code:02x}"
    for code in [*range(0x00, 0x20), 0x7F, *range(0x80, 0xA0)]
    if code not in (0x09, 0x0A, 0x0D)
}


def printable(text: str) -> str:
    r"""``text`` with every terminal control character written as its escape.

    Examples
    --------
    >>> printable("ore\x1b]0;owned\x07 zone")
    'ore\\x1b]0;owned\\x07 zone'
    """
    return text.translate(_CONTROLS)


class EscapedStream:
    """A text stream that writes what it is given through :func:`printable`,
    and what the stream's encoding cannot hold as backslash escapes (a
    non-ASCII file name on an ASCII terminal); anything else it delegates."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text):
        text = printable(text)
        try:
            return self._stream.write(text)
        except UnicodeEncodeError:
            encoding = getattr(self._stream, "encoding", None) or "ascii"
            safe = text.encode(encoding, "backslashreplace").decode(encoding)
            return self._stream.write(safe)

    def __getattr__(self, name):
        return getattr(self._stream, name)
