"""What ``geoml-math`` prints: the check table, the clean and compare summaries.

Plain text for people (``--json`` prints the reports themselves): one row a
count with a note on what a non-zero count means, numbers to three decimals
with thousands separators so that mine-grid coordinates show in full.
"""

from __future__ import annotations

__all__ = [
    "format_number",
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


def check_table(entry: dict) -> str:
    """One ``check`` entry as text: the file, its report, a table per layer."""
    r = entry["report"]
    lines = []
    what = entry["format"].upper()
    if entry.get("entities"):
        kinds = ", ".join(
            f"{c['entities']} {k}"
            + (f" ({c['faces']} faces)" if c["faces"] != c["entities"] else "")
            for k, c in entry["entities"].items()
        )
        n_layers = len(entry.get("layers", {}))
        what += f": {kinds} on {n_layers} layer{'s' * (n_layers != 1)}"
    lines.append(f"{entry['file']}  ({what})")
    lines.extend(report_lines(r, entry["defects"], indent="  "))
    layers = entry.get("layers", {})
    if len(layers) > 1:
        lines.append("  per layer:")
        width = max(len(n) for n in layers)
        lines.append(
            f"    {'layer':<{width}}  {'triangles':>9}  {'open':>6}  "
            f"{'reversed':>8}  {'degen':>5}  {'twins':>5}  {'touch':>5}  "
            f"{'pieces':>6}  closed  {'area':>12}  {'volume':>12}"
        )
        for name, item in layers.items():
            q = item["report"]
            lines.append(
                f"    {name:<{width}}  {q['triangles']:>9}  {q['open_edges']:>6}  "
                f"{q['reversed_edges']:>8}  {q['degenerate_faces']:>5}  "
                f"{q['twinned_face_groups']:>5}  {q['touching_edges']:>5}  "
                f"{q['components']:>6}  {'yes' if q['closed'] else 'no':<6}  "
                f"{format_number(q['area']):>12}  "
                f"{format_number(q['signed_volume']):>12}"
            )
    return "\n".join(lines)


def report_lines(r: dict, found: list[str], indent: str) -> list[str]:
    """The lines of one surface report, its defects (``found``) last."""

    def row(name, value, note=""):
        return f"{indent}{name:<21}{value:<16}{note}".rstrip()

    out = [row(*line) for line in _defect_rows(r)]
    out += [row(*line) for line in _shape_rows(r)]
    out += [row(*line) for line in _box_rows(r["bounding_box"])]
    if found:
        out.append(f"{indent}DEFECTS: " + "; ".join(found))
        out.append(f"{indent}  (geoml-math clean IN -o OUT repairs what can be)")
    else:
        out.append(f"{indent}no defects found")
    return out


def _defect_rows(r: dict) -> list[tuple[str, ...]]:
    """(name, value, note) of the counts, a note where a count is not zero."""
    return [
        (
            "vertices",
            str(r["vertices"]),
            f"{r['welded_vertices']} distinct once welded",
        ),
        ("triangles", str(r["triangles"])),
        (
            "open edges",
            str(r["open_edges"]),
            "" if r["open_edges"] == 0 else "outline of a sheet, or holes in a body",
        ),
        (
            "reversed edges",
            str(r["reversed_edges"]),
            "" if not r["reversed_edges"] else "some triangles face the wrong way",
        ),
        (
            "degenerate faces",
            str(r["degenerate_faces"]),
            "" if not r["degenerate_faces"] else "triangles with no area",
        ),
        (
            "twinned face groups",
            str(r["twinned_face_groups"]),
            ""
            if not r["twinned_face_groups"]
            else f"{r['twinned_faces']} triangles lying on one another",
        ),
        (
            "touching edges",
            str(r["touching_edges"]),
            "" if not r["touching_edges"] else "two pieces meet along a line",
        ),
        (
            "components",
            str(r["components"]),
            f"{r['closed_components']} closed, {r['inward_components']} wound inward"
            if r["closed_components"]
            else "",
        ),
    ]


def _shape_rows(r: dict) -> list[tuple[str, ...]]:
    """(name, value, note) of what the surface is: closed, single valued,
    its area and signed volume."""
    closed = r["closed"]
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
        (
            "signed volume",
            format_number(r["signed_volume"]),
            (
                "positive: faces outward"
                if r["signed_volume"] > 0
                else "negative: faces inward"
            )
            if closed
            else "meaningless: the surface is not closed",
        ),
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


def print_clean(src, out, before, after, steps, remaining) -> None:
    """What ``clean`` did: the counts before and after, the steps' tallies."""
    keys = [
        ("vertices", "vertices"),
        ("triangles", "triangles"),
        ("open_edges", "open edges"),
        ("reversed_edges", "reversed edges"),
        ("degenerate_faces", "degenerate faces"),
        ("twinned_face_groups", "twinned face groups"),
        ("touching_edges", "touching edges"),
        ("components", "components"),
        ("inward_components", "inward components"),
    ]
    print(f"cleaned {src} -> {out}")
    print(f"  {'':<21}{'before':>20}{'after':>20}")
    for key, label in keys:
        print(f"  {label:<21}{before[key]:>20}{after[key]:>20}")
    for key in ("area", "signed_volume"):
        label = key.replace("_", " ")
        was, now = format_number(before[key]), format_number(after[key])
        print(f"  {label:<21}{was:>20}{now:>20}")
    print(
        "  steps: dropped {dropped_degenerate_or_twinned} degenerate or twinned "
        "triangles; copied {split_vertices} vertices to split touching edges; "
        "flipped {flipped_triangles} triangles in {flipped_components} inward "
        "components; dropped {dropped_small_triangles} triangles in "
        "{dropped_small_components} small components".format(**steps)
    )
    if remaining:
        print("  still: " + "; ".join(remaining))
        if steps["split_vertices"]:
            print("  (split pieces still touch in space; a check welds them again)")


def print_compare(args, result) -> None:
    """What ``compare`` found: both surfaces' counts and the distances."""
    a, b = result["new"], result["reference"]
    print(f"new        {args.new}")
    print(f"reference  {args.reference}")
    print(f"  {'':<21}{'new':>16}{'reference':>16}")
    for key in ("vertices", "triangles", "open_edges", "reversed_edges", "components"):
        print(f"  {key.replace('_', ' '):<21}{a[key]:>16}{b[key]:>16}")
    for key in ("area", "signed_volume"):
        new, ref = format_number(a[key]), format_number(b[key])
        print(f"  {key.replace('_', ' '):<21}{new:>16}{ref:>16}")
    print(
        f"  Hausdorff distance   {format_number(result['hausdorff'])}"
        f"  (new->reference {format_number(result['new_to_reference'])}, "
        f"reference->new {format_number(result['reference_to_new'])})"
    )
    print(f"  area difference      {format_number(result['area_difference'])}")
    print(f"  volume difference    {format_number(result['volume_difference'])}")
    if result["beyond"]:
        print("  BEYOND TOLERANCE: " + "; ".join(result["beyond"]))
    else:
        print(f"  within tolerance {args.tolerance:g}")
